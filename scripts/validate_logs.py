#!/usr/bin/env python3
"""Validate hsim logs with tools that are not hsim's (docs/log-format.md, "What checks it").

usage: validate_logs.py SCHEMA_DIR FILE.mcap...

SCHEMA_DIR holds the official Foxglove JSON schemas exported from the npm package
@foxglove/schemas (scripts/node/export_schemas.mjs). For every file, with the official Python
mcap reader (CRCs validated):
- every foxglove.* schema embedded in the file is the official one, and hsim.State follows the
  schema rules Foxglove's parser enforces (no nullable types, every property typed or a oneOf
  of consts, no arrays of arrays);
- every message validates against its channel's schema with Python jsonschema;
- log times never decrease within a channel, publish time equals log time, and every
  timestamp field equals its message's log time;
- the summary's statistics match the messages read;
- /events has exactly one message per jump of the run's outcome (the "outcome" metadata).
"""

import json
import multiprocessing
import os
import sys

from jsonschema import Draft7Validator
from mcap.reader import make_reader


def lint_state_schema(schema, where="hsim.State"):
    """The rules of docs/log-format.md for hsim's own schema."""
    problems = []

    def walk(node, path):
        if not isinstance(node, dict):
            return
        t = node.get("type")
        if isinstance(t, list):
            problems.append(f"{path}: type is a list {t}")
        if t == "array":
            items = node.get("items", {})
            if isinstance(items, dict) and items.get("type") == "array":
                problems.append(f"{path}: array of arrays")
        for name, prop in node.get("properties", {}).items():
            if "type" not in prop:
                one = prop.get("oneOf")
                if not (isinstance(one, list) and one and all("const" in c for c in one)):
                    problems.append(f"{path}.{name}: no type")
            walk(prop, f"{path}.{name}")
        if isinstance(node.get("items"), dict):
            walk(node["items"], f"{path}[]")

    walk(schema, where)
    q = schema.get("properties", {}).get("q", {})
    if not all("const" in c for c in q.get("oneOf", [])) or not q.get("oneOf"):
        problems.append("q is not a oneOf of consts")
    return problems


def timestamps(node, out):
    """Every value of a key "timestamp" anywhere in a payload."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "timestamp" and isinstance(v, dict) and "sec" in v:
                out.append(v["sec"] * 1_000_000_000 + v["nsec"])
            else:
                timestamps(v, out)
    elif isinstance(node, list):
        for v in node:
            timestamps(v, out)


def check(args):
    schema_dir, path = args
    errors = []
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return [f"{path}: no summary or statistics"]
        validators = {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas[ch.schema_id]
            embedded = json.loads(schema.data)
            if schema.name.startswith("foxglove."):
                official_path = os.path.join(schema_dir, f"{schema.name}.json")
                with open(official_path) as g:
                    official = json.load(g)
                if embedded != official:
                    errors.append(f"{path}: {ch.topic}: embedded {schema.name} is not the official schema")
                validators[cid] = Draft7Validator(official)
            elif schema.name == "hsim.State":
                errors += [f"{path}: {p}" for p in lint_state_schema(embedded)]
                Draft7Validator.check_schema(embedded)
                validators[cid] = Draft7Validator(embedded)
            else:
                errors.append(f"{path}: {ch.topic}: unexpected schema {schema.name}")
        counts = {}
        last = {}
        events = 0
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            cid = channel.id
            counts[cid] = counts.get(cid, 0) + 1
            payload = json.loads(message.data)
            for e in validators[cid].iter_errors(payload):
                errors.append(f"{path}: {channel.topic} at {message.log_time}: {e.message}")
                break
            if last.get(cid, 0) > message.log_time:
                errors.append(f"{path}: {channel.topic}: log time decreased at {message.log_time}")
            last[cid] = message.log_time
            if message.publish_time != message.log_time:
                errors.append(f"{path}: {channel.topic}: publish time != log time")
            ts = []
            timestamps(payload, ts)
            if any(t != message.log_time for t in ts):
                errors.append(f"{path}: {channel.topic}: a timestamp differs from the log time {message.log_time}")
            if channel.topic == "/events":
                events += 1
            if len(errors) > 20:
                return errors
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
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    schema_dir, files = sys.argv[1], sys.argv[2:]
    with multiprocessing.Pool(min(len(files), os.cpu_count() or 1)) as pool:
        results = pool.map(check, [(schema_dir, f) for f in files])
    errors = [e for r in results for e in r]
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
