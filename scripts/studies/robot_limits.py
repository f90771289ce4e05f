#!/usr/bin/env python3
"""The real-robot study of docs/open-questions.md: gains for a TurtleBot3 Burger that respect its
limits and still pass the two obstacles (sweeps/turtlebot_gains.toml), against the thesis's
unicycle; then the success rate and time to the source against the control rate and the sensors'
noise, for the point mass and the unicycle (sweeps/noise_rate_pm.toml, sweeps/noise_rate_nh.toml).
Run from the repository root after `cargo build --release`: python3 scripts/studies/robot_limits.py.
Writes the tables between the <!-- robot:begin --> and <!-- robot:end --> markers of
docs/open-questions.md."""

import json
import os
import subprocess

from study_page import success_cell, sweep, write_between

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/robot"


def arrival(r):
    return float(r["first_arrival"]) if r["first_arrival"] else None


def gains_table():
    thesis = json.loads(subprocess.run(
        [HSIM, "run", "scenarios/nh_two_obstacles.toml", "--no-log", "--json"],
        check=True, capture_output=True, text=True).stdout)["outcome"]
    rows = sweep(HSIM, "turtlebot_gains", OUT)
    omegas = sorted({float(r["controller.omega"]) for r in rows})
    gains = sorted({float(r["controller.c_g"]) for r in rows})
    lines = ["| c_g | " + " | ".join(f"w = {w:g} rad/s (a w = {0.01 * w:g} m/s, w / k1 = {w / 8:g} rad/s)"
                                     for w in omegas) + " |",
             "|---|" + "---|" * len(omegas)]
    for g in gains:
        cells = []
        for w in omegas:
            r = next(r for r in rows if float(r["controller.omega"]) == w and float(r["controller.c_g"]) == g)
            t = arrival(r)
            if r["success"] == "true":
                cells.append(f"{t:.0f} s" if t is not None else "converged, no arrival")
            else:
                cells.append(f"**{r['status']}** (t = {float(r['t_end']):.0f} s)")
        lines.append(f"| {g:g} | " + " | ".join(cells) + " |")
    lines += ["", f"First arrival within 0.05 m of the source, sampled at 20 Hz within 0.22 m/s and "
              f"2.84 rad/s. The thesis's unicycle (`scenarios/nh_two_obstacles.toml`: w = 1000 rad/s, "
              f"a dither speed of 10 m/s, turning at 125 rad/s, continuous time) first arrives at "
              f"{thesis['first_arrival']:.0f} s."]
    return lines


def noise_table(name, vehicle):
    rows = sweep(HSIM, name, OUT)
    rates = sorted({float(r["sampling.rate"]) for r in rows})
    levels = []
    for r in rows:
        lv = (float(r["sampling.j_noise"]), float(r["sampling.range_noise"]))
        if lv not in levels:
            levels.append(lv)
    lines = [f"| {vehicle}: noise on J, ranging error (m) | "
             + " | ".join(f"{f:g} Hz: success, median first arrival" for f in rates) + " |",
             "|---|" + "---|" * len(rates)]
    for lv in levels:
        cells = []
        for f in rates:
            cells.append(success_cell([r for r in rows if float(r["sampling.rate"]) == f and (
                float(r["sampling.j_noise"]), float(r["sampling.range_noise"])) == lv]))
        lines.append(f"| {lv[0]:g}, {lv[1]:g} | " + " | ".join(cells) + " |")
    return lines


def main():
    os.makedirs(OUT, exist_ok=True)
    lines = gains_table()
    lines += [""] + noise_table("noise_rate_pm", "point mass")
    lines += [""] + noise_table("noise_rate_nh", "unicycle")
    write_between("robot", lines)


if __name__ == "__main__":
    main()
