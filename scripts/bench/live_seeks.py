#!/usr/bin/env python3
"""How long a seek takes in `hsim run --live`, for every scenario given: the wall time from a
seek request to the first /state sample at the seek's time (docs/foxglove.md, "Playback and
parameters"). Each scenario is served at 2 simulated s per wall s with its log written; the
client subscribes, waits WAIT wall seconds, seeks forward to t_final - 10 s, then back to 1 s.
Prints one line per scenario and the largest of each; a measurement, not a test (the machine's
load moves it).

usage: live_seeks.py HSIM SCENARIO.toml... [--wait 1.0] [--port 8799]
"""

import argparse
import asyncio
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import websockets

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "checks"))
import live_controls as lc  # noqa: E402


async def seek_latency(c, target):
    asked = time.monotonic()
    await c.playback(lc.PLAY, seek=target)
    while time.monotonic() - asked < 10:
        frame = await c.recv(10)
        if frame is None:
            break
        k, v = c.parse(frame)
        if k == "state" and target <= v[1] < target + lc.S // 10:
            return time.monotonic() - asked
    return float("inf")


async def measure(url, t_final, wait):
    for _ in range(100):
        try:
            ws = await websockets.connect(url, subprotocols=[lc.SUBPROTOCOL], max_size=None)
            break
        except OSError:
            await asyncio.sleep(0.1)
    async with ws:
        c = lc.Client(ws, 60)
        await c.wait_for("json", lambda m: m["op"] == "serverInfo")
        await c.subscribe_state()
        await c.wait_for("state", within=10)
        _ = [f async for f in c.frames(wait)]
        forward = await seek_latency(c, int((t_final - 10) * lc.S))
        back = await seek_latency(c, lc.S)
        return forward, back


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("hsim")
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--wait", type=float, default=1.0)
    ap.add_argument("--port", type=int, default=8799)
    a = ap.parse_args()
    worst = [0.0, 0.0]
    for f in a.scenarios:
        t_final = tomllib.loads(Path(f).read_text())["t_final"]
        with tempfile.TemporaryDirectory() as out:
            p = subprocess.Popen([a.hsim, "run", "--live", "--port", str(a.port), "--speed", "2",
                                  "--out", out, f], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
            try:
                fwd, back = asyncio.run(measure(f"ws://127.0.0.1:{a.port}", t_final, a.wait))
            finally:
                p.send_signal(2)
                p.wait()
        worst = [max(worst[0], fwd), max(worst[1], back)]
        print(f"{Path(f).stem:40s} t_final {t_final:7.0f} s  forward {fwd * 1e3:7.0f} ms  "
              f"back {back * 1e3:5.0f} ms", flush=True)
    print(f"largest: forward {worst[0] * 1e3:.0f} ms, back {worst[1] * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
