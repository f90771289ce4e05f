#!/usr/bin/env python3
"""Check that a Foxglove layout refers to the real topics and fields of an hsim log.

usage: check_layout.py LAYOUT.json FILE.mcap

Every message path of a Plot or State Transitions panel ("/topic.field"), every topic of the
3D panel and the Log panel's topic must exist in the log, and every field must be a field of
its topic's protobuf schema.
"""

import json
import sys

from google.protobuf import descriptor_pb2
from mcap.reader import make_reader


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    layout = json.load(open(sys.argv[1]))
    with open(sys.argv[2], "rb") as f:
        summary = make_reader(f).get_summary()
    props = {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
        package, _, name = schema.name.rpartition(".")
        fields = [
            f.name
            for file in fds.file
            if file.package == package
            for m in file.message_type
            if m.name == name
            for f in m.field
        ]
        props[ch.topic] = set(fields)
    refs = []
    for pid, cfg in layout["configById"].items():
        kind = pid.split("!")[0]
        paths = [p["value"] for p in cfg.get("paths", [])]
        if "xAxisPath" in cfg:
            paths.append(cfg["xAxisPath"]["value"])
        for p in paths:
            topic, _, field = p.partition(".")
            refs.append((pid, topic, field))
        if kind == "3D":
            refs += [(pid, t, "") for t in cfg.get("topics", {})]
            if cfg.get("followTf") not in ("map",):
                raise SystemExit(f"{pid}: follows {cfg.get('followTf')}, expected map")
        if kind == "RosOut":
            refs.append((pid, cfg["topicToRender"], ""))
    problems = []
    for pid, topic, field in refs:
        if topic not in props:
            problems.append(f"{pid}: no topic {topic} in the log")
        elif field and field.split(".")[0] not in props[topic]:
            problems.append(f"{pid}: {topic} has no field {field}")
    if problems:
        raise SystemExit("\n".join(problems))
    ids = set(layout["configById"])
    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])
    missing = [l for l in leaves(layout["layout"]) if l not in ids]
    if missing:
        raise SystemExit(f"layout tree names panels without a config: {missing}")
    print(f"{sys.argv[1]}: {len(refs)} references, all in {sys.argv[2]}")


if __name__ == "__main__":
    main()
