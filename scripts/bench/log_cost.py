#!/usr/bin/env python3
"""What a log costs: CPU (user + sys, whole process) and file size of `hsim run --threads 1`
with and without the log, median of alternated runs (docs/performance.md, "What the log costs").

usage: log_cost.py [--runs N] [--hsim BIN] [--baseline BIN] SCENARIO [SETTING ...]

Each SETTING is `key=value` lines for the [log] table (for example `compression=lz4` or
`rate=1000`); every setting is run logged, and the scenario once with --no-log, alternating
run by run so that the machine's drift falls on all of them alike. A --baseline binary (an
older build) is measured in the same rounds, with and without its default log.
"""

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile


def cpu_of(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def variant(text, name, setting):
    """The scenario text with its name and [log] keys replaced."""
    text = re.sub(r'(?m)^name = "[^"]*"', f'name = "{name}"', text)
    keys = dict(kv.split("=", 1) for kv in setting.split(",") if kv)
    if "[log]" not in text:
        text += "\n[log]\n"
    for k, v in keys.items():
        text = re.sub(rf"(?m)^{k} = .*$\n?", "", text)
        if not v.replace(".", "", 1).isdigit():
            v = f'"{v}"'
        text = text.replace("[log]\n", f"[log]\n{k} = {v}\n", 1)
    return text


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--hsim", default="target/release/hsim")
    ap.add_argument("--baseline")
    ap.add_argument("scenario")
    ap.add_argument("settings", nargs="*", default=[""])
    a = ap.parse_args()
    text = open(a.scenario).read()
    tmp = tempfile.mkdtemp(prefix="hsim-logcost-")
    cases = []
    binaries = [(a.baseline, [""])] if a.baseline else []
    binaries.append((a.hsim, a.settings))
    for b, (binary, settings) in enumerate(binaries):
        cases.append((binary, "no log", None))
        for i, setting in enumerate(settings):
            path = os.path.join(tmp, f"v{b}_{i}.toml")
            with open(path, "w") as f:
                f.write(variant(text, f"v{b}_{i}", setting))
            cases.append((binary, setting or "default", path))
    cpu = {k: [] for k in range(len(cases))}
    size = {}
    for _ in range(a.runs):
        for k, (binary, _, path) in enumerate(cases):
            if path is None:
                cmd = [binary, "run", a.scenario, "--threads", "1", "--no-log"]
            else:
                out = os.path.join(tmp, f"out{k}")
                cmd = [binary, "run", path, "--threads", "1", "--out", out]
            cpu[k].append(cpu_of(cmd))
            if path is not None:
                name = os.path.splitext(os.path.basename(path))[0]
                size[k] = os.path.getsize(os.path.join(out, f"{name}.mcap"))
    print(f"{a.scenario}, median of {a.runs} alternated runs, --threads 1")
    print(f"{'binary':<28} {'log':<24} {'CPU s':>7} {'vs no log':>10} {'file MB':>9}")
    base = {}
    for k, (binary, label, path) in enumerate(cases):
        m = statistics.median(cpu[k])
        if path is None:
            base[binary] = m
        ratio = m / base[binary] - 1.0
        mb = f"{size[k] / 1e6:.1f}" if k in size else "-"
        print(f"{binary[-28:]:<28} {label:<24} {m:7.3f} {ratio:+9.1%} {mb:>9}")


if __name__ == "__main__":
    sys.exit(main())
