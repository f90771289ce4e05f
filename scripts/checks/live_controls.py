#!/usr/bin/env python3
"""Foxglove's playback controls and Parameters panel against `hsim run --live`, spoken by a
client that is not hsim's (the Python `websockets` package, subprotocol foxglove.sdk.v1), as
docs/foxglove.md describes them.

usage: live_controls.py URL --hsim HSIM --scenario FILE [--timeout S]
       live_controls.py URL --after-end LOG [--speed X] [--timeout S]

In the first form the server must be serving FILE at 2 simulated s per wall s with its
horizon well past 20 s. Checks, in order, and exits non-zero at the first that fails:
  - serverInfo advertises time, playbackControl and parameters, with the range 0 to t_final;
  - time messages arrive and grow;
  - pause: no /state for a second; play: /state again;
  - a seek forward to t = 10 s and a seek back to t = 5 s: the next /state samples start there;
  - getParameters lists perturbation.epsilon; setting it to 0.05 restarts the run from t = 0
    with a new session, and getParameters then gives 0.05;
  - sensor.eta = 1.5 is refused with an error status holding the words `hsim run` prints
    for the same value in a file, and the run goes on.
Every seek is answered by its first sample within a second.

In the second form the server runs with --stay at a high speed and writes LOG. Checks: the run
ends (playback state "ended"); perturbation.epsilon = 0.05 reruns it to a new end, and LOG's
metadata then records epsilon = 0.05; a seek after the end to t_final - 100 s plays from there
within a second and ends again.
"""

import argparse
import asyncio
import json
import re
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import websockets

sys.path.insert(0, str(Path(__file__).resolve().parent))
from live_client import SUBPROTOCOL, message_class  # noqa: E402

MESSAGE_DATA, TIME, PLAYBACK_STATE = 0x01, 0x02, 0x05
PLAY, PAUSE = 0, 1
STATUS = {0: "playing", 1: "paused", 2: "buffering", 3: "ended"}
SPEED = 2.0  # --speed sets it
S = 1_000_000_000
SEEK_WITHIN = 1.0


def fail(what):
    raise SystemExit(f"FAIL: {what}")


class Client:
    def __init__(self, ws, timeout):
        self.ws = ws
        self.deadline = time.monotonic() + timeout
        self.channels = {}
        self.server_infos = []
        self.state_cls = None
        self.state_sub = None
        self.seq = 0
        self.playbacks = []

    async def recv(self, within):
        """The next frame, or None after `within` seconds."""
        left = min(within, self.deadline - time.monotonic())
        if left <= 0:
            fail("the whole check took longer than its timeout")
        try:
            return await asyncio.wait_for(self.ws.recv(), left)
        except asyncio.TimeoutError:
            return None

    async def frames(self, seconds):
        """Every frame of the next `seconds`, each as (kind, payload)."""
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            frame = await self.recv(left)
            if frame is not None:
                yield self.parse(frame)

    def parse(self, frame):
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg["op"] == "serverInfo":
                self.server_infos.append(msg)
            elif msg["op"] == "advertise":
                for ch in msg["channels"]:
                    self.channels[ch["topic"]] = ch
            return ("json", msg)
        op = frame[0]
        if op == MESSAGE_DATA:
            sub, log_time = struct.unpack_from("<IQ", frame, 1)
            return ("state" if sub == self.state_sub else "data", (sub, log_time, frame[13:]))
        if op == TIME:
            return ("time", struct.unpack_from("<Q", frame, 1)[0])
        if op == PLAYBACK_STATE:
            status, now, speed, did_seek, n = struct.unpack_from("<BQfBI", frame, 1)
            rid = frame[19:19 + n].decode()
            state = dict(status=STATUS[status], time=now, speed=speed, did_seek=bool(did_seek),
                         request_id=rid)
            self.playbacks.append(state)
            return ("playback", state)
        return ("other", frame)

    async def wait_for(self, kind, pred=lambda _: True, within=5.0, what=None):
        end = time.monotonic() + within
        while (left := end - time.monotonic()) > 0:
            frame = await self.recv(left)
            if frame is None:
                break
            k, v = self.parse(frame)
            if k == kind and pred(v):
                return v
        fail(f"no {what or kind} within {within} s")

    async def subscribe_state(self):
        while "/state" not in self.channels:
            await self.wait_for("json", lambda m: m["op"] == "advertise", what="advertise")
        ch = self.channels["/state"]
        self.state_cls = message_class(ch)
        self.state_sub = 1
        await self.ws.send(json.dumps({"op": "subscribe",
                                       "subscriptions": [{"id": 1, "channelId": ch["id"]}]}))

    async def playback(self, command, seek=None):
        self.seq += 1
        rid = f"r{self.seq}"
        body = struct.pack("<BfBQI", command, SPEED, seek is not None, seek or 0, len(rid))
        await self.ws.send(bytes([0x03]) + body + rid.encode())
        return await self.wait_for("playback", lambda p: p["request_id"] == rid,
                                   what=f"playback state for {rid}")

    async def parameters(self, op, **body):
        self.seq += 1
        rid = f"p{self.seq}"
        await self.ws.send(json.dumps({"op": op, "id": rid, **body}))
        msg = await self.wait_for(
            "json", lambda m: m["op"] == "parameterValues" and m.get("id") == rid,
            what=f"parameterValues for {rid}")
        return {p["name"]: p.get("value") for p in msg["parameters"]}


async def check_seek(c, target, within=1.5):
    """After a seek to `target` (ns): the /state samples that follow start at it, the first
    within SEEK_WITHIN seconds."""
    asked = time.monotonic()
    state = await c.playback(PLAY, seek=target)
    if not state["did_seek"] or state["time"] != target:
        fail(f"seek to {target / S} s answered {state}")
    times, latency = [], None
    async for k, v in c.frames(within):
        if k == "state":
            times.append(v[1])
            if latency is None and target <= v[1] < target + S // 20:
                latency = time.monotonic() - asked
    if latency is None or latency > SEEK_WITHIN:
        fail(f"seek to {target / S} s: first sample after {latency} s")
    # Samples already on their way when the seek came may arrive first; a few at most.
    first = next((i for i, t in enumerate(times) if target <= t < target + S // 20), None)
    if first is None or first > 5:
        fail(f"after the seek to {target / S} s the samples were {[t / S for t in times[:10]]}")
    rest = times[first:]
    if any(b < a for a, b in zip(rest, rest[1:])) or min(rest) < target:
        fail(f"after the seek to {target / S} s the samples went back")
    print(f"seek to {target / S:.0f} s: the next /state samples start at {rest[0] / S:.3f} s "
          f"after {latency * 1e3:.0f} ms ({len(rest)} in {within} s, {first} in flight before)")


def loader_words(hsim, scenario):
    """What `hsim run` says of `eta = 1.5` in the scenario file."""
    text = Path(scenario).read_text()
    bad, n = re.subn(r"(?m)^eta\s*=\s*[0-9.]+", "eta = 1.5", text)
    if n != 1:
        fail("the scenario has no `eta =` line to make invalid")
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / Path(scenario).name
        p.write_text(bad)
        r = subprocess.run([hsim, "run", "--no-log", str(p)], capture_output=True, text=True)
    if r.returncode != 2:
        fail(f"hsim run of eta = 1.5 exited {r.returncode}")
    m = re.search(r"`sensor\.eta`:? ([^\n]*)", r.stderr)
    if not m:
        fail(f"hsim run did not name sensor.eta: {r.stderr}")
    return m.group(1).strip()


async def run(url, hsim, scenario, timeout):
    words = loader_words(hsim, scenario)
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        c = Client(ws, timeout)
        await c.wait_for("json", lambda m: m["op"] == "serverInfo", what="serverInfo")
        info = c.server_infos[0]
        caps = set(info["capabilities"])
        for cap in ("time", "playbackControl", "parameters"):
            if cap not in caps:
                fail(f"capability {cap} not advertised: {sorted(caps)}")
        print(f"capabilities: {sorted(caps)}; range {info.get('dataStartTime')} to "
              f"{info.get('dataEndTime')}")
        if "dataStartTime" not in info or "dataEndTime" not in info:
            fail("no time range")
        await c.subscribe_state()

        times = [v async for k, v in c.frames(2.0) if k == "time"]
        if len(times) < 10 or any(b < a for a, b in zip(times, times[1:])) or times[-1] <= times[0]:
            fail(f"time messages: {len(times)}, {times[:3]} ... {times[-3:]}")
        print(f"time: {len(times)} messages in 2 s, {times[0] / S:.2f} s to {times[-1] / S:.2f} s")

        state = await c.playback(PAUSE)
        if state["status"] != "paused":
            fail(f"pause answered {state}")
        _ = [f async for f in c.frames(0.3)]  # what was already on its way
        during = [v for k, v in [f async for f in c.frames(1.0)] if k == "state"]
        if during:
            fail(f"{len(during)} /state messages while paused")
        state = await c.playback(PLAY)
        after = [v for k, v in [f async for f in c.frames(1.0)] if k == "state"]
        if state["status"] != "playing" or not after:
            fail(f"play answered {state} and {len(after)} /state followed")
        print(f"pause: no /state for 1 s; play: {len(after)} /state in the next second")

        await check_seek(c, 10 * S)
        await check_seek(c, 5 * S)

        values = await c.parameters("getParameters", parameterNames=[])
        if values.get("perturbation.epsilon") != 0:
            fail(f"perturbation.epsilon is {values.get('perturbation.epsilon')!r}")
        sessions = len(c.server_infos)
        set_to = await c.parameters(
            "setParameters", parameters=[{"name": "perturbation.epsilon", "value": 0.05}])
        if set_to.get("perturbation.epsilon") != 0.05:
            fail(f"setParameters answered {set_to}")
        first = None
        async for k, v in c.frames(3.0):
            if k == "state" and len(c.server_infos) > sessions:
                first = v[1]
                break
        if first is None or first > S // 10:
            fail(f"no new session with samples from t = 0 after the set (first: {first})")
        if c.server_infos[-1].get("sessionId") == c.server_infos[0].get("sessionId"):
            fail("the session id did not change")
        values = await c.parameters("getParameters", parameterNames=["perturbation.epsilon"])
        if values != {"perturbation.epsilon": 0.05}:
            fail(f"after the set, getParameters gives {values}")
        print(f"perturbation.epsilon = 0.05: new session, samples from {first / S:.3f} s")

        await ws.send(json.dumps({"op": "setParameters", "id": "bad",
                                  "parameters": [{"name": "sensor.eta", "value": 1.5}]}))
        status = await c.wait_for("json", lambda m: m["op"] == "status", what="status")
        if status["level"] != 2 or words not in status["message"]:
            fail(f"sensor.eta = 1.5: status {status}, expected the words {words!r}")
        values = await c.parameters("getParameters", parameterNames=["sensor.eta"])
        if values.get("sensor.eta") != 0.9:
            fail(f"the refused value was taken: {values}")
        going = [v for k, v in [f async for f in c.frames(1.0)] if k == "state"]
        if not going:
            fail("the run stopped after the refused value")
        print(f"sensor.eta = 1.5 refused: {status['message']!r}; the run goes on")


def log_epsilon(log):
    """perturbation.epsilon in the parameters LOG's metadata records."""
    from mcap.reader import make_reader
    with open(log, "rb") as f:
        for m in make_reader(f).iter_metadata():
            if "parameters" in m.metadata:
                return json.loads(m.metadata["parameters"])["perturbation"]["epsilon"]
    fail(f"{log} records no parameters")


async def after_end(url, log, timeout):
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        c = Client(ws, timeout)
        await c.wait_for("json", lambda m: m["op"] == "serverInfo", what="serverInfo")
        end = int(c.server_infos[0]["dataEndTime"]["sec"]) * S
        await c.subscribe_state()
        ended = lambda p: p["status"] == "ended"  # noqa: E731
        await c.wait_for("playback", ended, within=timeout / 3, what="the end of the run")
        print(f"ended; the log records epsilon = {log_epsilon(log)}")
        await c.parameters("setParameters",
                           parameters=[{"name": "perturbation.epsilon", "value": 0.05}])
        await c.wait_for("playback", ended, within=timeout / 3, what="the end of the rerun")
        if log_epsilon(log) != 0.05:
            fail(f"after the rerun the log records epsilon = {log_epsilon(log)}")
        print("perturbation.epsilon = 0.05: rerun to its end; the log records epsilon = 0.05")
        # What the rerun sent faster than this client reads is still on its way: let it pass.
        while [f async for f in c.frames(0.3)]:
            pass
        seen = len(c.playbacks)
        await check_seek(c, end - 100 * S, within=0.5)
        if not any(ended(p) for p in c.playbacks[seen:]):
            await c.wait_for("playback", ended, within=timeout / 3, what="the end after the seek")
        print("the replay after the seek ended again")


def main():
    global SPEED
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("--hsim")
    ap.add_argument("--scenario")
    ap.add_argument("--after-end", metavar="LOG")
    ap.add_argument("--speed", type=float, default=SPEED)
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()
    SPEED = a.speed
    if a.after_end:
        asyncio.run(after_end(a.url, a.after_end, a.timeout))
    elif a.hsim and a.scenario:
        asyncio.run(run(a.url, a.hsim, a.scenario, a.timeout))
    else:
        ap.error("give --hsim and --scenario, or --after-end")


if __name__ == "__main__":
    sys.exit(main())
