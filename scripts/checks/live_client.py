#!/usr/bin/env python3
"""A Foxglove WebSocket client that is not hsim's, for `hsim run --live` (docs/foxglove.md).

usage: live_client.py URL [--topics /state,/tf] [--count N] [--timeout S]

Connects with the Foxglove SDK server's subprotocol (foxglove.sdk.v1) using the Python
`websockets` package, reads serverInfo and the channel advertisements, subscribes to the
topics, and decodes at least N messages of each: with the protobuf schema the server
advertised (google.protobuf's descriptor pool), and for foxglove.* schemas also with Foxglove's
official classes (PyPI foxglove-schemas-protobuf), which must agree. Checks that log times never
decrease within a topic and that every message's timestamp equals its log time. Prints what it
read and the simulated-to-wall speed it saw; exits non-zero on any failure.
"""

import argparse
import asyncio
import base64
import importlib
import json
import struct
import sys
import time

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def message_class(channel):
    """The class of a protobuf channel, built from its advertised FileDescriptorSet."""
    if channel["schemaEncoding"] != "protobuf" or channel["encoding"] != "protobuf":
        raise SystemExit(f"{channel['topic']}: not protobuf: {channel['schemaEncoding']}")
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def official_class(schema_name):
    if not schema_name.startswith("foxglove."):
        return None
    short = schema_name.split(".", 1)[1]
    return getattr(importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2"), short)


async def run(url, topics, count, timeout):
    deadline = time.monotonic() + timeout
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        if ws.subprotocol != SUBPROTOCOL:
            raise SystemExit(f"server chose subprotocol {ws.subprotocol!r}")
        channels = {}
        server = None
        while not all(t in channels for t in topics):
            msg = json.loads(await asyncio.wait_for(ws.recv(), deadline - time.monotonic()))
            if msg["op"] == "serverInfo":
                server = msg["name"]
            elif msg["op"] == "advertise":
                for ch in msg["channels"]:
                    channels[ch["topic"]] = ch
        subs = {}
        for i, t in enumerate(topics, start=1):
            ch = channels[t]
            subs[i] = (t, message_class(ch), official_class(ch["schemaName"]))
        await ws.send(json.dumps({
            "op": "subscribe",
            "subscriptions": [{"id": i, "channelId": channels[t]["id"]} for i, (t, _, _) in subs.items()],
        }))
        got = {t: [] for t in topics}
        started = None
        while min(len(v) for v in got.values()) < count:
            frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            if isinstance(frame, str) or frame[0] != MESSAGE_DATA:
                continue
            sub, log_time = struct.unpack_from("<IQ", frame, 1)
            started = started or time.monotonic()
            topic, cls, official = subs[sub]
            data = frame[13:]
            decoded = cls.FromString(data)
            if official is not None:
                same = json_format.MessageToDict(official.FromString(data))
                if same != json_format.MessageToDict(decoded):
                    raise SystemExit(f"{topic}: the official class and the advertised schema disagree")
            ts = decoded.timestamp
            if ts.seconds * 1_000_000_000 + ts.nanos != log_time:
                raise SystemExit(f"{topic}: timestamp differs from the log time {log_time}")
            if got[topic] and log_time < got[topic][-1]:
                raise SystemExit(f"{topic}: log time decreased at {log_time}")
            got[topic].append(log_time)
        wall = time.monotonic() - started
    span = max(v[-1] - v[0] for v in got.values()) * 1e-9
    counts = ", ".join(f"{t}: {len(v)}" for t, v in got.items())
    print(f"{server}: decoded {counts}; {span:.2f} simulated s in {wall:.2f} wall s "
          f"(speed {span / max(wall, 1e-9):.1f})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("--topics", default="/state,/tf")
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()
    asyncio.run(run(a.url, a.topics.split(","), a.count, a.timeout))


if __name__ == "__main__":
    sys.exit(main())
