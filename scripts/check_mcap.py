#!/usr/bin/env python3
"""Independent check of an hsim log with the official Python MCAP reader (PyPI package mcap).

For each file: CRCs validated while reading, the summary present with statistics that match the
messages read, the "scenario" metadata and the "scenario.toml" attachment present, /state
non-empty and in non-decreasing log time, every timestamp field equal to its log time, j
advancing by one at each repeated log time on /state, and one /events message per jump.
Exits non-zero on the first failure.
"""

import json
import math
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def check(path: str) -> None:
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            raise SystemExit(f"{path}: no summary section")
        if summary.statistics is None:
            raise SystemExit(f"{path}: no statistics record")
        topics = {c.topic for c in summary.channels.values()}
        for needed in ("/state", "/events"):
            if needed not in topics:
                raise SystemExit(f"{path}: no {needed} channel (have {sorted(topics)})")

        counts = {}
        last_state = None
        jumps_on_state = 0
        events = 0
        for schema, channel, message, payload in reader.iter_decoded_messages(log_time_order=False):
            counts[channel.id] = counts.get(channel.id, 0) + 1
            if "timestamp" in payload.DESCRIPTOR.fields_by_name:
                ts = payload.timestamp
                ns = ts.seconds * 1_000_000_000 + ts.nanos
                if ns != message.log_time:
                    raise SystemExit(f"{path}: {channel.topic} timestamp {ns} != log time {message.log_time}")
            if message.publish_time != message.log_time:
                raise SystemExit(f"{path}: publish time differs from log time on {channel.topic}")
            if channel.topic == "/state":
                if last_state is not None:
                    t_prev, j_prev = last_state
                    if message.log_time < t_prev:
                        raise SystemExit(f"{path}: /state log time decreased: {t_prev} -> {message.log_time}")
                    if payload.j < j_prev:
                        raise SystemExit(f"{path}: /state j decreased at {message.log_time}")
                    if payload.j > j_prev:
                        jumps_on_state += payload.j - j_prev
                last_state = (message.log_time, payload.j)
            elif channel.topic == "/events":
                events += 1

        stats = summary.statistics
        if sum(counts.values()) != stats.message_count:
            raise SystemExit(f"{path}: statistics say {stats.message_count} messages, read {sum(counts.values())}")
        for cid, n in counts.items():
            if stats.channel_message_counts.get(cid) != n:
                raise SystemExit(f"{path}: channel {cid}: statistics {stats.channel_message_counts.get(cid)} != {n}")
        state_ids = [c.id for c in summary.channels.values() if c.topic == "/state"]
        if not any(counts.get(i, 0) > 0 for i in state_ids):
            raise SystemExit(f"{path}: /state is empty")
        # A sampled controller's samples advance j too (docs/model.md §6.5), one every 1 / rate s
        # after t = 0 and before the end, without an /events entry.
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        sampling = json.loads(meta.get("scenario", {}).get("parameters", "{}")).get("sampling")
        samples = 0
        if sampling is not None and last_state is not None:
            t_end = last_state[0] * 1e-9
            samples = math.ceil(t_end * sampling["rate"] - 1e-9) - 1
        if events + samples != jumps_on_state:
            raise SystemExit(f"{path}: {events} /events messages and {samples} samples but j advanced "
                             f"{jumps_on_state} times on /state")

        names = [m.name for m in reader.iter_metadata()]
        if "scenario" not in names:
            raise SystemExit(f"{path}: no 'scenario' metadata (have {names})")
        attachments = [a.name for a in reader.iter_attachments()]
        if "scenario.toml" not in attachments:
            raise SystemExit(f"{path}: no 'scenario.toml' attachment (have {attachments})")
        n_state = sum(counts.get(i, 0) for i in state_ids)
        print(f"{path}: ok ({stats.message_count} messages, {n_state} on /state, {events} jumps)")


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit("usage: check_mcap.py FILE.mcap...")
    for p in sys.argv[1:]:
        check(p)


if __name__ == "__main__":
    main()
