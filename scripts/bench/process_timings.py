#!/usr/bin/env python3
"""hsim against a plain C loop of the same equations, as whole processes (docs/performance.md).

usage: process_timings.py [--rounds N] [--hsim BIN] [--plain-loop BIN] [--reference BIN]
                          [--only single|sweeps]

Times, in each round and one after the other (alternated, so that the machine's drift falls on
all of them alike), the wall clock of:

  plain loop           PLAIN_LOOP 1500 32 (scripts/bench/plain_loop.c built with gcc -O2, unless
                       --plain-loop names another build)
  reference            REFERENCE 1500 32, where --reference names another loop of the same
                       equations taking the same arguments (timed alongside, and the single
                       runs' ratios printed against it too)
  pm_no_obstacle       hsim run scenarios/pm_no_obstacle.toml --no-log --threads 1 (1500 s)
  pm_two_obstacles     the same for scenarios/pm_two_obstacles.toml cut to 1500 s
  nh_two_obstacles     the same for scenarios/nh_two_obstacles.toml cut to 1500 s (the unicycle)
  bench16_pm single    hsim sweep sweeps/bench16_pm.toml --threads 1 --scalar (16 single runs)
  bench16_pm lockstep  hsim sweep sweeps/bench16_pm.toml --threads 1
  bench16_nh ...       the same for sweeps/bench16_nh.toml (the unicycle)

and prints the medians and the ratios: each single run against the plain loop, each sweep in
lockstep against its 16 single runs. Run it from the repository's root after
`cargo build --release`.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def wall_of(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def cut(scenario, t_final, tmp):
    """A copy of `scenario` with its horizon set to `t_final`."""
    text = open(os.path.join(ROOT, scenario)).read()
    text, n = re.subn(r"(?m)^t_final = [^#\n]*", f"t_final = {t_final}", text, count=1)
    if n != 1:
        sys.exit(f"{scenario}: no t_final line")
    path = os.path.join(tmp, os.path.basename(scenario))
    open(path, "w").write(text)
    return path


def plain_loop(given, tmp):
    if given:
        return given
    exe = os.path.join(tmp, "plain_loop")
    src = os.path.join(ROOT, "scripts", "bench", "plain_loop.c")
    subprocess.run(["gcc", "-O2", "-o", exe, src, "-lm"], check=True)
    return exe


def cases(a, tmp):
    hsim = a.hsim
    single = [
        ("plain loop", [plain_loop(a.plain_loop, tmp), "1500", "32"]),
    ] + ([("reference", [a.reference, "1500", "32"])] if a.reference else []) + [
        ("pm_no_obstacle", [hsim, "run", os.path.join(ROOT, "scenarios/pm_no_obstacle.toml"),
                            "--no-log", "--threads", "1"]),
        ("pm_two_obstacles", [hsim, "run", cut("scenarios/pm_two_obstacles.toml", 1500.0, tmp),
                              "--no-log", "--threads", "1"]),
        ("nh_two_obstacles", [hsim, "run", cut("scenarios/nh_two_obstacles.toml", 1500.0, tmp),
                              "--no-log", "--threads", "1"]),
    ]
    sweeps = []
    for name in ["bench16_pm", "bench16_nh"]:
        sweep = os.path.join(ROOT, "sweeps", f"{name}.toml")
        out = os.path.join(tmp, name)
        base = [hsim, "sweep", sweep, "--threads", "1", "--out", out]
        sweeps.append((f"{name} single", base + ["--scalar"]))
        sweeps.append((f"{name} lockstep", base))
    return {"single": single, "sweeps": sweeps, None: single + sweeps}[a.only]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--hsim", default=os.path.join(ROOT, "target/release/hsim"))
    ap.add_argument("--plain-loop", help="a built plain loop taking T_FINAL STEPS_PER_PERIOD")
    ap.add_argument("--reference", help="another loop of the same equations, timed alongside")
    ap.add_argument("--only", choices=["single", "sweeps"])
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="hsim-timings-")
    todo = cases(a, tmp)
    walls = {label: [] for label, _ in todo}
    for r in range(a.rounds):
        for label, cmd in todo:
            walls[label].append(wall_of(cmd))
        print(f"round {r + 1}: " + ", ".join(f"{l} {w[-1]:.3f}" for l, w in walls.items()),
              file=sys.stderr)
    med = {label: statistics.median(w) for label, w in walls.items()}
    for label, w in walls.items():
        print(f"{label:<22} median {med[label]:7.3f} s   min {min(w):7.3f}   max {max(w):7.3f}")
    for loop in ["plain loop", "reference"]:
        if loop in med:
            for label in ["pm_no_obstacle", "pm_two_obstacles", "nh_two_obstacles"]:
                print(f"{label} / {loop}: {med[label] / med[loop]:.3f}")
    for name in ["bench16_pm", "bench16_nh"]:
        if f"{name} single" in med:
            ratio = med[f"{name} lockstep"] / med[f"{name} single"]
            print(f"{name} lockstep / single runs, 1 thread: {ratio:.3f}")


if __name__ == "__main__":
    main()
