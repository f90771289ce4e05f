#!/usr/bin/env python3
"""Validate hsim logs with readers and schemas that are not hsim's (docs/log-format.md, "What
checks it").

usage: validate_logs.py FILE.mcap...

For every file, with the official Python mcap reader (CRCs validated) and its protobuf decoder
(PyPI mcap-protobuf-support), and Foxglove's own protobuf definitions (PyPI
foxglove-schemas-protobuf, generated from the same .proto files as the npm @foxglove/schemas):
- every channel and schema is protobuf; every foxglove.* schema embedded in the file defines
  its messages exactly as the official definition does (every field: name, number, type,
  label, message type), and hsim.State is a valid descriptor with the fields of
  docs/log-format.md;
- every message of a foxglove.* channel decodes with the official class, with no field the
  official definition lacks, and equals what the mcap decoder makes of it with the file's own
  schema; every hsim.State message decodes with the file's schema;
- log times never decrease within a channel, publish time equals log time, every timestamp
  field equals its message's log time, and /state and /tf agree on the position at each time;
- the summary's statistics match the messages read;
- /events has exactly one message per jump of the run's outcome (the "outcome" metadata).
"""

import importlib
import multiprocessing
import os
import sys

from google.protobuf import descriptor_pb2, json_format, unknown_fields
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

STATE_FIELDS = {
    "timestamp": 1, "t": 2, "j": 3, "x": 4, "y": 5, "heading": 6, "q": 7, "p": 8, "r": 9,
    "c": 10, "J": 11, "J_q": 12, "distance": 13,
}


def official_class(schema_name):
    """foxglove.X -> the class X of foxglove_schemas_protobuf.X_pb2."""
    short = schema_name.split(".", 1)[1]
    module = importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2")
    return getattr(module, short)


def messages_of(fds_bytes):
    """Every message type of a FileDescriptorSet: full name -> {field name: shape}."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(fds_bytes)
    out = {}

    def walk(prefix, msg):
        name = f"{prefix}.{msg.name}" if prefix else msg.name
        out[name] = {
            f.name: (f.number, f.type, f.label, f.type_name.lstrip(".")) for f in msg.field
        }
        for nested in msg.nested_type:
            walk(name, nested)

    for f in fds.file:
        for m in f.message_type:
            walk(f.package, m)
    return out


def official_messages(cls):
    """The same, for the official class and every file it depends on."""
    fds = descriptor_pb2.FileDescriptorSet()
    seen = set()

    def add(fd):
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        proto = descriptor_pb2.FileDescriptorProto()
        fd.CopyToProto(proto)
        fds.file.append(proto)

    add(cls.DESCRIPTOR.file)
    return messages_of(fds.SerializeToString())


def unknown(msg, path=""):
    """Paths of fields in `msg` (recursively) that its definition does not have."""
    found = [path or "(top)"] if len(unknown_fields.UnknownFieldSet(msg)) else []
    for field, value in msg.ListFields():
        if field.type != field.TYPE_MESSAGE:
            continue
        items = value if field.is_repeated else [value]
        for i, v in enumerate(items):
            found += unknown(v, f"{path}.{field.name}[{i}]")
    return found


def timestamps(msg, out):
    """Every `timestamp` field anywhere in a decoded message, in nanoseconds."""
    for field, value in msg.ListFields():
        if field.type != field.TYPE_MESSAGE:
            continue
        items = value if field.is_repeated else [value]
        for v in items:
            if field.name == "timestamp":
                out.append(v.seconds * 1_000_000_000 + v.nanos)
            else:
                timestamps(v, out)


def check_schemas(path, summary):
    errors = []
    classes = {}
    for cid, ch in summary.channels.items():
        schema = summary.schemas[ch.schema_id]
        if schema.encoding != "protobuf" or ch.message_encoding != "protobuf":
            errors.append(f"{path}: {ch.topic}: not protobuf ({schema.encoding}, {ch.message_encoding})")
            continue
        embedded = messages_of(schema.data)
        if schema.name.startswith("foxglove."):
            cls = official_class(schema.name)
            official = official_messages(cls)
            for name, fields in official.items():
                if embedded.get(name) != fields:
                    errors.append(f"{path}: {ch.topic}: {name} differs from the official definition")
            classes[cid] = cls
        elif schema.name == "hsim.State":
            fields = embedded.get("hsim.State", {})
            for name, number in STATE_FIELDS.items():
                if fields.get(name, (None,))[0] != number:
                    errors.append(f"{path}: hsim.State: field {name} is not number {number}")
            extra = [f for f, shape in fields.items() if f not in STATE_FIELDS]
            if any(fields[f][1] != descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE for f in extra):
                errors.append(f"{path}: hsim.State: an extra state is not a double")
        else:
            errors.append(f"{path}: {ch.topic}: unexpected schema {schema.name}")
    return errors, classes


def check(path):
    errors = []
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return [f"{path}: no summary or statistics"]
        errors, classes = check_schemas(path, summary)
        if errors:
            return errors
        counts, last, events = {}, {}, 0
        positions = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            cid = channel.id
            counts[cid] = counts.get(cid, 0) + 1
            at = f"{path}: {channel.topic} at {message.log_time}"
            if cid in classes:
                official = classes[cid].FromString(message.data)
                extra = unknown(official)
                if extra:
                    errors.append(f"{at}: fields the official definition lacks: {extra}")
                if json_format.MessageToDict(official) != json_format.MessageToDict(decoded):
                    errors.append(f"{at}: the official class and the file's schema disagree")
            if last.get(cid, 0) > message.log_time:
                errors.append(f"{at}: log time decreased")
            last[cid] = message.log_time
            if message.publish_time != message.log_time:
                errors.append(f"{at}: publish time != log time")
            ts = []
            timestamps(decoded, ts)
            if not ts or any(t != message.log_time for t in ts):
                errors.append(f"{at}: a timestamp is missing or differs from the log time")
            if channel.topic == "/state":
                if decoded.q not in (1, 2):
                    errors.append(f"{at}: q = {decoded.q}")
                positions.setdefault(message.log_time, {})["state"] = (decoded.x, decoded.y)
            elif channel.topic == "/tf":
                tr = decoded.translation
                positions.setdefault(message.log_time, {})["tf"] = (tr.x, tr.y)
            elif channel.topic == "/events":
                events += 1
            if len(errors) > 20:
                return errors
        mismatched = [t for t, p in positions.items() if p.get("state") is None or p.get("state") != p.get("tf")]
        if mismatched:
            errors.append(f"{path}: /state and /tf disagree on the position, first at {min(mismatched)}")
        stats = summary.statistics
        if sum(counts.values()) != stats.message_count:
            errors.append(f"{path}: statistics count {stats.message_count}, read {sum(counts.values())}")
        for cid, n in counts.items():
            if stats.channel_message_counts.get(cid) != n:
                errors.append(f"{path}: channel {cid}: statistics {stats.channel_message_counts.get(cid)}, read {n}")
        outcome = {m.name: m.metadata for m in reader.iter_metadata()}.get("outcome")
        if outcome is None:
            errors.append(f"{path}: no outcome metadata")
        elif int(outcome["jumps"]) != events:
            errors.append(f"{path}: {events} /events messages for {outcome['jumps']} jumps in the outcome")
        if not errors:
            print(f"{path}: valid ({stats.message_count} messages, {events} events)", flush=True)
    return errors


def main():
    files = sys.argv[1:]
    if not files:
        raise SystemExit(__doc__)
    with multiprocessing.Pool(min(len(files), os.cpu_count() or 1)) as pool:
        results = pool.map(check, files)
    errors = [e for r in results for e in r]
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
