#!/usr/bin/env python3
"""Check hsim logs with readers and schemas that are not hsim's (docs/log-format.md, "What
checks it").

usage: check_logs.py FILE.mcap...

For every file, in one pass, with the official Python mcap reader (CRCs validated) and its
protobuf decoder (PyPI mcap-protobuf-support), and Foxglove's own protobuf definitions (PyPI
foxglove-schemas-protobuf, generated from the same .proto files as the npm @foxglove/schemas):
- the file: a summary with statistics that match the messages read, /state and /events
  channels, the "scenario" and "outcome" metadata and the "scenario.toml" attachment;
- the schemas: every channel and schema is protobuf; every foxglove.* schema embedded in the
  file defines its messages exactly as the official definition does (every field: name,
  number, type, label, message type), and hsim.State is a valid descriptor with the fields of
  docs/log-format.md;
- the messages: every message of a foxglove.* channel decodes with the official class, with no
  field the official definition lacks, and equals what the mcap decoder makes of it with the
  file's own schema; every hsim.State message decodes with the file's schema;
- the times: log times never decrease within a channel, publish time equals log time, every
  timestamp field equals its message's log time, and /state and /tf agree on the position at
  each time, and on the attitude: /tf's rotation takes the body's x axis to the direction of
  the heading and the pitch on /state (0 where there is none);
- the field: /field, when present, is a grid of whole rows of one float32 field J;
- space: in a log of a run in space (hsim.State has z, number 64), /state and /tf agree on z
  too, /world draws the source and every sphere of the parameters (centre and diameter) as
  spheres and no discs, each sphere where its motion puts it at the message's time
  (docs/model.md (10.20)-(10.21)), once at t = 0 when no sphere moves and at t = 0 and every
  /state time when one does, /vehicle draws the sensor as a ball of diameter 2c, and
  /trajectory's poses leave the plane when the start is off it;
- the jumps: /events has exactly one message per jump of the run's outcome, and j on /state
  advances once per jump and once per sample of a sampled controller (docs/model.md §6.5).
Exits 1 if any file fails, after printing every failure (at most 20 per file).
"""

import importlib
import json
import math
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
Z_FIELD = ("z", 64)
MAX_ERRORS = 20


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
    """The channels' schemas against the official definitions; the official class of each
    foxglove.* channel."""
    errors = []
    classes = {}
    topics = {c.topic for c in summary.channels.values()}
    for needed in ("/state", "/events"):
        if needed not in topics:
            errors.append(f"{path}: no {needed} channel (have {sorted(topics)})")
    for cid, ch in summary.channels.items():
        schema = summary.schemas[ch.schema_id]
        if schema.encoding != "protobuf" or ch.message_encoding != "protobuf":
            errors.append(f"{path}: {ch.topic}: not protobuf ({schema.encoding}, {ch.message_encoding})")
            continue
        embedded = messages_of(schema.data)
        if schema.name.startswith("foxglove."):
            cls = official_class(schema.name)
            for name, fields in official_messages(cls).items():
                if embedded.get(name) != fields:
                    errors.append(f"{path}: {ch.topic}: {name} differs from the official definition")
            classes[cid] = cls
        elif schema.name == "hsim.State":
            fields = embedded.get("hsim.State", {})
            for name, number in STATE_FIELDS.items():
                if fields.get(name, (None,))[0] != number:
                    errors.append(f"{path}: hsim.State: field {name} is not number {number}")
            if "z" in fields and fields["z"][0] != Z_FIELD[1]:
                errors.append(f"{path}: hsim.State: field z is not number {Z_FIELD[1]}")
            extra = [f for f in fields if f not in STATE_FIELDS and f != "z"]
            if any(fields[f][1] != descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE for f in extra):
                errors.append(f"{path}: hsim.State: an extra state is not a double")
        else:
            errors.append(f"{path}: {ch.topic}: unexpected schema {schema.name}")
    return errors, classes


class Messages:
    """What one pass over the messages finds: counts, /state's jumps, /events, positions."""

    def __init__(self, path, classes):
        self.path, self.classes = path, classes
        self.errors = []
        self.counts, self.last = {}, {}
        self.events, self.state_jumps = 0, 0
        self.last_state = None
        self.positions = {}
        self.noses = {}
        self.scenes = {}
        self.space = False

    def add(self, channel, message, decoded):
        cid = channel.id
        self.counts[cid] = self.counts.get(cid, 0) + 1
        at = f"{self.path}: {channel.topic} at {message.log_time}"
        if cid in self.classes:
            official = self.classes[cid].FromString(message.data)
            extra = unknown(official)
            if extra:
                self.errors.append(f"{at}: fields the official definition lacks: {extra}")
            if json_format.MessageToDict(official) != json_format.MessageToDict(decoded):
                self.errors.append(f"{at}: the official class and the file's schema disagree")
        if self.last.get(cid, 0) > message.log_time:
            self.errors.append(f"{at}: log time decreased")
        self.last[cid] = message.log_time
        if message.publish_time != message.log_time:
            self.errors.append(f"{at}: publish time != log time")
        ts = []
        timestamps(decoded, ts)
        if not ts or any(t != message.log_time for t in ts):
            self.errors.append(f"{at}: a timestamp is missing or differs from the log time")
        if channel.topic == "/state":
            self.add_state(at, message, decoded)
        elif channel.topic == "/tf":
            tr, q = decoded.translation, decoded.rotation
            self.positions.setdefault(message.log_time, {})["tf"] = (tr.x, tr.y, tr.z)
            # The body's x axis under the rotation: the first column of its matrix.
            nose = (1 - 2 * (q.y * q.y + q.z * q.z), 2 * (q.x * q.y + q.w * q.z), 2 * (q.x * q.z - q.w * q.y))
            self.noses.setdefault(message.log_time, {})["tf"] = nose
        elif channel.topic in ("/world", "/vehicle", "/trajectory"):
            self.scenes.setdefault(channel.topic, []).append(decoded)
        elif channel.topic == "/events":
            self.events += 1
        elif channel.topic == "/field":
            self.add_field(at, decoded)

    def add_field(self, at, g):
        """/field: a foxglove.Grid of whole rows of float32 J (docs/log-format.md)."""
        float32 = 7
        fields = [(f.name, f.offset, f.type) for f in g.fields]
        if fields != [("J", 0, float32)] or g.cell_stride != 4:
            self.errors.append(f"{at}: fields {fields}, cell stride {g.cell_stride}: not one float32 J")
        elif g.row_stride != 4 * g.column_count or g.column_count == 0 or len(g.data) % g.row_stride:
            self.errors.append(f"{at}: {len(g.data)} bytes are not whole rows of {g.column_count} cells")

    def add_state(self, at, message, decoded):
        if decoded.q not in (1, 2):
            self.errors.append(f"{at}: q = {decoded.q}")
        if self.last_state is not None:
            j_prev = self.last_state[1]
            if decoded.j < j_prev:
                self.errors.append(f"{at}: j decreased")
            self.state_jumps += max(decoded.j - j_prev, 0)
        self.last_state = (message.log_time, decoded.j)
        z = getattr(decoded, "z", 0.0)
        self.space = self.space or "z" in [f.name for f in decoded.DESCRIPTOR.fields]
        self.positions.setdefault(message.log_time, {})["state"] = (decoded.x, decoded.y, z)
        psi, theta = decoded.heading, getattr(decoded, "pitch", 0.0)
        nose = (math.cos(theta) * math.cos(psi), math.cos(theta) * math.sin(psi), math.sin(theta))
        self.noses.setdefault(message.log_time, {})["state"] = nose


def check_totals(path, reader, summary, seen):
    """The statistics, the metadata and the attachment against what the messages showed."""
    errors = []
    mismatched = [t for t, p in seen.positions.items() if p.get("state") is None or p.get("state") != p.get("tf")]
    if mismatched:
        errors.append(f"{path}: /state and /tf disagree on the position, first at {min(mismatched)}")
    far = lambda a, b: any(abs(u - v) > 1e-9 for u, v in zip(a, b))
    turned = [t for t, n in seen.noses.items() if "state" not in n or far(n["state"], n.get("tf", ()))]
    if turned:
        errors.append(f"{path}: /tf's rotation is not the heading and pitch on /state, first at {min(turned)}")
    stats = summary.statistics
    if sum(seen.counts.values()) != stats.message_count:
        errors.append(f"{path}: statistics count {stats.message_count}, read {sum(seen.counts.values())}")
    for cid, n in seen.counts.items():
        if stats.channel_message_counts.get(cid) != n:
            errors.append(f"{path}: channel {cid}: statistics {stats.channel_message_counts.get(cid)}, read {n}")
    if seen.last_state is None:
        errors.append(f"{path}: /state is empty")
    meta = {m.name: m.metadata for m in reader.iter_metadata()}
    for needed in ("scenario", "outcome"):
        if needed not in meta:
            errors.append(f"{path}: no '{needed}' metadata (have {sorted(meta)})")
    outcome = meta.get("outcome")
    if outcome is not None and int(outcome["jumps"]) != seen.events:
        errors.append(f"{path}: {seen.events} /events messages for {outcome['jumps']} jumps in the outcome")
    # A sampled controller's samples advance j too, one every 1 / rate s after t = 0 and before
    # the end, without an /events entry.
    sampling = json.loads(meta.get("scenario", {}).get("parameters", "{}")).get("sampling")
    samples = 0
    if sampling is not None and seen.last_state is not None:
        samples = math.ceil(seen.last_state[0] * 1e-9 * sampling["rate"] - 1e-9) - 1
    if seen.events + samples != seen.state_jumps:
        errors.append(f"{path}: {seen.events} /events messages and {samples} samples but j advanced "
                      f"{seen.state_jumps} times on /state")
    if seen.space:
        errors += check_space(path, json.loads(meta.get("scenario", {}).get("parameters", "{}")), seen)
    attachments = [a.name for a in reader.iter_attachments()]
    if "scenario.toml" not in attachments:
        errors.append(f"{path}: no 'scenario.toml' attachment (have {attachments})")
    return errors


def sphere_at(o, t):
    """The centre at t of the parameters' sphere `o` (docs/model.md (10.20)-(10.21)), and whether
    it moves."""
    m = o.get("motion") or {"kind": "static"}
    if m["kind"] == "linear":
        v, at = m["velocity"], m.get("at", 0.0)
        return [c + u * (t - at) for c, u in zip(o["center"], v)], any(u != 0 for u in v)
    if m["kind"] == "orbit":
        a, (x, y, z), r = m.get("phase", 0.0) + m["rate"] * t, m["center"], m["radius"]
        return [x + r * math.cos(a), y + r * math.sin(a), z], m["rate"] != 0
    return o["center"], False


def check_world3(path, params, seen):
    """/world in space: the source and every sphere where it is at the message's time, sent at
    t = 0 and, while a sphere moves, again at every /state time."""
    errors = []
    obstacles = params.get("obstacles", [])
    moving = any(sphere_at(o, 0.0)[1] for o in obstacles)
    # Exact for a sphere standing still; a moving one's centre is computed here with libm.
    tol = 1e-9 if moving else 1e-12
    close = lambda a, b: abs(a - b) <= tol * max(1.0, abs(a), abs(b))
    times = []
    for world in seen.scenes.get("/world", []):
        e = world.entities[0]
        ns = e.timestamp.seconds * 10**9 + e.timestamp.nanos
        times.append(ns)
        if e.cylinders or len(e.spheres) != 1 + len(obstacles):
            errors.append(f"{path}: /world: {len(e.cylinders)} discs and {len(e.spheres)} spheres "
                          f"for a source and {len(obstacles)} spheres")
            break
        for s, o in zip(e.spheres[1:], obstacles):
            at, (c, _) = s.pose.position, sphere_at(o, ns * 1e-9)
            if not all(close(a, b) for a, b in zip((at.x, at.y, at.z), c)) or not close(s.size.x, 2 * o["radius"]):
                errors.append(f"{path}: /world at {ns} ns: a sphere at {(at.x, at.y, at.z)}, size {s.size.x}: "
                              f"not the parameters' {c}, radius {o['radius']}")
    states = {t for t, p in seen.positions.items() if "state" in p}
    want = sorted({0} | states) if moving else [0]
    if times != want:
        what = "moving spheres" if moving else "spheres standing still"
        errors.append(f"{path}: /world sent {len(times)} times with {what}, not at t = 0"
                      f"{' and every /state time' if moving else ' only'} ({len(want)})")
    return errors


def check_space(path, params, seen):
    """A run in space: its spheres on /world, its sensor ball on /vehicle, its path in 3-D."""
    errors = check_world3(path, params, seen)
    close = lambda a, b: abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))
    for v in seen.scenes.get("/vehicle", []):
        e = v.entities[0]
        c = float(next(kv.value for kv in e.metadata if kv.key == "sensor_radius"))
        if e.cylinders or not any(close(s.size.x, 2 * c) for s in e.spheres):
            errors.append(f"{path}: /vehicle: no sensor ball of diameter {2 * c}")
    start_z = params.get("vehicle", {}).get("start", [0, 0, 0])[2]
    poses = [p for t in seen.scenes.get("/trajectory", []) for p in t.poses]
    if start_z != 0 and not any(p.position.z != 0 for p in poses):
        errors.append(f"{path}: /trajectory stays in the plane z = 0 from a start at z = {start_z}")
    return errors


def check(path):
    """Every failure of one file, or [] after printing that it is valid."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return [f"{path}: no summary or statistics"]
        errors, classes = check_schemas(path, summary)
        if errors:
            return errors
        seen = Messages(path, classes)
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            seen.add(channel, message, decoded)
            if len(seen.errors) > MAX_ERRORS:
                return seen.errors
        errors = seen.errors + check_totals(path, reader, summary, seen)
        if not errors:
            n_state = sum(n for cid, n in seen.counts.items() if summary.channels[cid].topic == "/state")
            print(f"{path}: valid ({summary.statistics.message_count} messages, {n_state} on /state, "
                  f"{seen.events} jumps)", flush=True)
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
