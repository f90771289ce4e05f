#!/usr/bin/env python3
"""Check a sweep's runs in one view (`hsim sweep --mcap-ensemble`, docs/foxglove.md) with
readers and schemas that are not hsim's.

usage: check_ensemble.py FILE.mcap [SUMMARY.csv]

With the official Python mcap reader (CRCs validated) and its protobuf decoder, and Foxglove's
own protobuf definitions, as check_logs.py reads a run's log:
- the channels: one /world and otherwise only /runs/<run id>/trajectory, every one
  foxglove.SceneUpdate in protobuf, its embedded schema defining its messages exactly as the
  official definition does;
- the messages: every one decodes with the official class, with no field the definition lacks,
  equals what the mcap decoder makes of it with the file's own schema, and is at log time 0 with
  every timestamp 0; one message per channel; each path one entity with one line strip of at
  least two points;
- the statistics count the messages read; the metadata: a record `sweep` whose `runs` is the
  number of paths, and a record `runs/<run id>` per path;
- with SUMMARY.csv: the paths are the summary's runs in its order, and each run's record carries
  its assignments, status and final distance as the summary has them.
Exits 1 after printing every failure.
"""

import csv
import re
import sys

from google.protobuf import json_format
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from check_logs import messages_of, official_class, official_messages, timestamps, unknown

RUN_TOPIC = re.compile(r"^/runs/([0-9a-f]{16})/trajectory$")


def check_channels(summary, errors):
    """The run ids of the path channels, in channel order; the official class of each channel."""
    ids, classes = [], {}
    worlds = 0
    for cid in sorted(summary.channels):
        ch = summary.channels[cid]
        schema = summary.schemas[ch.schema_id]
        if ch.topic == "/world":
            worlds += 1
        elif RUN_TOPIC.match(ch.topic):
            ids.append(RUN_TOPIC.match(ch.topic).group(1))
        else:
            errors.append(f"unexpected topic {ch.topic}")
        if (schema.name, schema.encoding, ch.message_encoding) != ("foxglove.SceneUpdate", "protobuf", "protobuf"):
            errors.append(f"{ch.topic}: {schema.name} in {schema.encoding}/{ch.message_encoding}")
            continue
        cls = official_class(schema.name)
        embedded = messages_of(schema.data)
        for name, fields in official_messages(cls).items():
            if embedded.get(name) != fields:
                errors.append(f"{ch.topic}: {name} differs from the official definition")
        classes[cid] = cls
    if worlds != 1:
        errors.append(f"{worlds} /world channels")
    return ids, classes


def check_message(channel, message, decoded, cls, errors):
    at = f"{channel.topic}"
    official = cls.FromString(message.data)
    extra = unknown(official)
    if extra:
        errors.append(f"{at}: fields the official definition lacks: {extra}")
    if json_format.MessageToDict(official) != json_format.MessageToDict(decoded):
        errors.append(f"{at}: the official class and the file's schema disagree")
    ts = []
    timestamps(decoded, ts)
    if message.log_time != 0 or message.publish_time != 0 or any(t != 0 for t in ts):
        errors.append(f"{at}: not at time 0")
    if RUN_TOPIC.match(channel.topic):
        lines = [l for e in decoded.entities for l in e.lines]
        if len(decoded.entities) != 1 or len(lines) != 1:
            errors.append(f"{at}: {len(decoded.entities)} entities, {len(lines)} lines")
        elif lines[0].type != 0 or len(lines[0].points) < 2:
            errors.append(f"{at}: line of type {lines[0].type} with {len(lines[0].points)} points")


def check_summary(path, ids, meta, errors):
    """The paths against the sweep's summary: the same runs, assignments and outcomes."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if [r["run_id"] for r in rows] != ids:
        errors.append(f"the paths are not the runs of {path} in its order")
        return
    keys = list(rows[0])[2:list(rows[0]).index("status")] if rows else []
    for r in rows:
        m = meta.get(f"runs/{r['run_id']}", {})
        for k in keys + ["status", "final_distance"]:
            if m.get(k) != r[k]:
                errors.append(f"run {r['run_id']}: {k} is {m.get(k)!r}, the summary has {r[k]!r}")


def main():
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    path = sys.argv[1]
    errors = []
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise SystemExit(f"{path}: no summary or statistics")
        ids, classes = check_channels(summary, errors)
        counts = {}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.id] = counts.get(channel.id, 0) + 1
            if channel.id in classes:
                check_message(channel, message, decoded, classes[channel.id], errors)
        if sum(counts.values()) != summary.statistics.message_count:
            errors.append(f"statistics count {summary.statistics.message_count}, read {sum(counts.values())}")
        if sorted(counts) != sorted(summary.channels) or any(n != 1 for n in counts.values()):
            errors.append("not one message on every channel")
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    if meta.get("sweep", {}).get("runs") != str(len(ids)):
        errors.append(f"metadata 'sweep' says {meta.get('sweep', {}).get('runs')} runs, {len(ids)} paths")
    missing = [i for i in ids if f"runs/{i}" not in meta]
    if missing:
        errors.append(f"no metadata record for runs {missing[:5]}")
    if len(sys.argv) == 3:
        check_summary(sys.argv[2], ids, meta, errors)
    for e in errors:
        print(f"{path}: {e}", file=sys.stderr)
    if errors:
        raise SystemExit(1)
    print(f"{path}: valid ({len(ids)} runs, {summary.statistics.message_count} messages)")


if __name__ == "__main__":
    main()
