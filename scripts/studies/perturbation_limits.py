#!/usr/bin/env python3
"""Runs the perturbation-limit sweeps of docs/reproduction.md ("Perturbation limits") and writes
their tables into that page between the <!-- limits:begin --> and <!-- limits:end --> markers.
Run from the repository root after `cargo build --release`: python3 scripts/studies/perturbation_limits.py
(about fifteen minutes on two cores; `--resume` continues an interrupted call from the summaries
already in out/limits/, which is right only with the same binary). Each table row comes from the sweep's limits.csv and
summary.csv in out/limits/<sweep>/, and each sweep's picture (`hsim plot` of its folder) goes to
docs/figures/sweeps/<sweep>.svg."""

import csv
import os
import subprocess
import sys

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/limits"
PAGE = "docs/reproduction.md"

READING = {
    ("per_axis", "velocity"): "printed band, velocity (5.1)",
    ("line", "velocity"): "line-holding, velocity (5.3)",
    ("per_axis", "measurement"): "band, J at x + e",
    ("per_axis", "measurement_minus"): "band, J at x - e",
    ("per_axis", "output"): "band, y = J_q + e",
}
THESIS = {"pm": "0.34", "nh": "1.05 to 1.1", "des": "86.1"}


FIGURES = "docs/figures/sweeps"


def sweep(name):
    """Runs sweeps/NAME.toml, draws its picture into docs/figures/sweeps/NAME.svg, and returns
    its limit rows and summary rows."""
    out = f"{OUT}/{name}"
    # Only when asked: a summary left by an earlier binary would be taken for this one's.
    resume = ["--resume"] if "--resume" in sys.argv[1:] else []
    subprocess.run([HSIM, "sweep", f"sweeps/{name}.toml", "--out", out, *resume], check=True,
                   stdout=subprocess.DEVNULL)
    os.makedirs(FIGURES, exist_ok=True)
    subprocess.run([HSIM, "plot", out, "-o", f"{FIGURES}/{name}.svg", "--title", name], check=True)
    limits = list(csv.DictReader(open(f"{out}/limits.csv")))
    summary = list(csv.DictReader(open(f"{out}/summary.csv")))
    return limits, summary


def unquote(v):
    return v.strip('"')


def limit(row):
    if row["result"] == "bracketed":
        return f"{float(row['lower']):.4g} to {float(row['upper']):.4g}"
    if row["result"] == "above_high":
        return f"> {float(row['lower']):.4g} (never fails)"
    return f"< {float(row['upper'] or row['lower']):.4g}"


def readings_table():
    res = {law: sweep(f"readings_{law}")[0] for law in ("pm", "nh", "des")}
    lines = ["| reading (docs/model.md §5) | point mass | unicycle (c_g = 0.8) | DES, m = 2 |",
             "|---|---|---|---|"]
    for i, key in enumerate(READING):
        cells = [limit(res[law][i]) for law in ("pm", "nh", "des")]
        assert tuple(unquote(res["pm"][i][k]) for k in ("perturbation.shape", "perturbation.enters")) == key
        lines.append(f"| {READING[key]} | " + " | ".join(cells) + " |")
    lines.append("| **thesis** | " + " | ".join(f"**{THESIS[l]}**" for l in ("pm", "nh", "des")) + " |")
    return lines


def axis_table(name, header, cells):
    """A table of the limit at each point of sweeps/NAME.toml: `cells(row)` gives the cells before
    the limit."""
    limits, _ = sweep(name)
    lines = ["| " + " | ".join(header) + " | limit, line-holding reading |",
             "|---" * (len(header) + 1) + "|"]
    for r in limits:
        lines.append("| " + " | ".join(cells(r)) + f" | {limit(r)} |")
    return lines


def gain_table():
    def cells(r):
        cg = float(r["controller.c_g"])
        return [f"{cg:g}", f"{cg * 0.01 / 4:g}"]
    return axis_table("nh_descent_gain", ["unicycle c_g", "averaged descent rate c_g a / 4"], cells)


def gamma_table():
    return axis_table("des_line_gamma", ["DES gamma"], lambda r: [f"{float(r['controller.gamma']):g}"])


def sensitivity_table():
    return axis_table("line_sensitivity_pm", ["start", "(mu, lambda)", "delta"], lambda r: [
        r["vehicle.start"], f"({r['hysteresis.mu']}, {r['hysteresis.lambda']})", r["barrier.delta"]])


def hysteresis_table():
    limits, summary = sweep("line_hysteresis_pm")
    lines = ["| mu | lambda | band beta | D2 jumps at epsilon = 0 | limit, line-holding reading |",
             "|---|---|---|---|---|"]
    for r in limits:
        zero = [s for s in summary if s["point"] == r["point"] and float(s["perturbation.epsilon"]) == 0.0]
        d2 = zero[0]["d2"] if zero else "-"
        lines.append(f"| {r['hysteresis.mu']} | {r['hysteresis.lambda']} | {r['hysteresis.band']} | {d2} | {limit(r)} |")
    return lines


def smooth_table(hybrid_pm):
    limits, _ = sweep("smooth_line_limit")
    return ["| law (start (-0.5, 0), obstacle (1, 0), line-holding reading) | limit |", "|---|---|",
            f"| smooth baseline (docs/model.md §6.4) | {limit(limits[0])} |",
            f"| hybrid ESC | {hybrid_pm} |"]


def band_table():
    lines = ["| sweep (printed band, docs/model.md (5.1)) | limit |", "|---|---|"]
    for name in ["pm_eps_limit_one_obstacle", "pm_eps_limit_two_obstacles", "pm_eps_limit_box_window",
                 "nh_eps_limit_one_obstacle", "nh_eps_limit_two_obstacles",
                 "des_eps_limit_one_obstacle", "des_eps_limit_two_obstacles"]:
        limits, _ = sweep(name)
        lines.append(f"| `{name}` | {limit(limits[0])} |")
    return lines


def main():
    readings = readings_table()
    hybrid_pm = readings[3].split(" | ")[1]
    blocks = [
        "Readings against controllers (`sweeps/readings_{pm,nh,des}.toml`):", "", *readings, "",
        "The unicycle's descent gain (`sweeps/nh_descent_gain.toml`):", "", *gain_table(), "",
        "DES's estimator gain (`sweeps/des_line_gamma.toml`):", "", *gamma_table(), "",
        "Sensitivity of the point mass's line-holding limit (`sweeps/line_sensitivity_pm.toml`):", "",
        *sensitivity_table(), "",
        "Hysteresis and mode switches (`sweeps/line_hysteresis_pm.toml`):", "", *hysteresis_table(), "",
        "The obstruction (`sweeps/smooth_line_limit.toml`):", "", *smooth_table(hybrid_pm), "",
        "The printed band on the shipped geometries (`sweeps/*_eps_limit_*.toml`, Table A.1 start or "
        "(-0.5, 0.1)):", "", *band_table(),
    ]
    text = open(PAGE).read()
    begin, end = "<!-- limits:begin -->", "<!-- limits:end -->"
    a, b = text.index(begin) + len(begin), text.index(end)
    text = text[:a] + "\n" + "\n".join(blocks) + "\n" + text[b:]
    open(PAGE, "w").write(text)
    print("\n".join(blocks))


if __name__ == "__main__":
    sys.exit(main())
