#!/usr/bin/env python3
"""The moving-obstacle study of docs/open-questions.md: an obstacle crosses the point mass's
straight path at x = 1 at 0.25 to 32 times the vehicle's averaged speed, on the path 40 s before
to 40 s after the vehicle would be there (sweeps/moving_crossing.toml), and one pass and one
failure drawn. Run from the repository root after `cargo build --release`:
python3 scripts/studies/moving_obstacles.py. Writes the table between the <!-- moving:begin --> and
<!-- moving:end --> markers of docs/open-questions.md and the figures
docs/figures/moving_pass.svg and docs/figures/moving_fail.svg."""

import csv
import json
import os
import subprocess

from study_page import write_between, write_scenario

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/moving"
BASE = "scenarios/pm_crossing_obstacle.toml"
# The vehicle's averaged speed from the start to x = 1 without the obstacle (1.5 m in 140 s).
V_BAR = 0.0107


def variant(name, speed, at):
    """The base scenario with the obstacle at `speed` m/s, on the path at t = `at`."""
    text = open(BASE).read()
    old = 'motion = { kind = "linear", velocity = [0.0, -0.16], at = 120.0 }'
    assert old in text
    text = text.replace(old, f'motion = {{ kind = "linear", velocity = [0.0, {-speed}], at = {at} }}')
    text = text.replace('name = "pm_crossing_obstacle"', f'name = "{name}"')
    text = text.replace("#:schema ../docs/", "#:schema ../../docs/")
    return write_scenario(OUT, name, text)


def main():
    os.makedirs(OUT, exist_ok=True)
    sweep = f"{OUT}/sweep"
    subprocess.run([HSIM, "sweep", "sweeps/moving_crossing.toml", "--out", sweep],
                   check=True, stdout=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(f"{sweep}/summary.csv")))
    speeds, ats = [], []
    grid = {}
    for r in rows:
        v = -json.loads(r["obstacles[0].motion.velocity"])[1]
        at = float(r["obstacles[0].motion.at"])
        speeds += [v] if v not in speeds else []
        ats += [at] if at not in ats else []
        grid[(v, at)] = r
    lines = ["| obstacle speed (m/s) | / vehicle's | " + " | ".join(f"on the path at {a:g} s" for a in ats) + " |",
             "|---|---|" + "---|" * len(ats)]
    for v in speeds:
        cells = []
        for a in ats:
            r = grid[(v, a)]
            if r["status"] == "converged":
                cells.append(f"pass, {float(r['min_clearance']):.3f}")
            else:
                cells.append(f"**{r['status']}** at {float(r['t_end']):.1f} s, {float(r['min_clearance']):.3f}")
        lines.append(f"| {v:g} | {v / V_BAR:.2g} | " + " | ".join(cells) + " |")
    passed = sum(r["status"] == "converged" for r in rows)
    lines += ["", f"{passed} of {len(rows)} runs converge without collision; each cell gives the "
              "status and the smallest clearance (m)."]
    # The figures: the slowest failure at t = 140 s, and the fastest pass beside it.
    fail = min((v for v in speeds if grid[(v, 140.0)]["status"] != "converged"), default=None)
    ok = max((v for v in speeds if grid[(v, 140.0)]["status"] == "converged"), default=None)
    for tag, v in (("pass", ok), ("fail", fail)):
        if v is None:
            continue
        path = variant(f"moving_{tag}", v, 140.0)
        subprocess.run([HSIM, "plot", path, "-o", f"docs/figures/moving_{tag}.svg",
                        "--title", f"obstacle at {v:g} m/s ({v / V_BAR:.2g} x the vehicle's averaged "
                        f"speed), on the path at t = 140 s", "--wedges"],
                       check=True, stdout=subprocess.DEVNULL)
    write_between("moving", lines)


if __name__ == "__main__":
    main()
