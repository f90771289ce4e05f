#!/usr/bin/env python3
"""The DES-with-momentum study of docs/open-questions.md: time to first arrival and final
distance for orders m = 2, 4, 6, 8 under the first-order flow, the heavy ball and Nesterov's
ODE (docs/model.md (6.7)), without and with the two obstacles, and the perturbation limit of each
under the line-holding reading (sweeps/des_momentum_limit.toml). Run from the repository root
after `cargo build --release`: python3 scripts/studies/des_momentum.py. Writes the tables between the
<!-- momentum:begin --> and <!-- momentum:end --> markers of docs/open-questions.md."""

import csv
import json
import os
import subprocess

from study_page import write_between, write_scenario

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/momentum"
TWO = "[[obstacles]]\ncenter = [0.0, 0.428571]\n[[obstacles]]\ncenter = [1.75, 0.178571]\n"


def scenario(order, acc, obstacles):
    name = f"des_m{order}_{acc}_{'two' if obstacles else 'none'}"
    text = (f'name = "{name}"\nt_final = 200.0\n[vehicle]\nstart = [-0.5, 0.5]\n'
            f'[controller]\nkind = "des"\norder = {order}\nacceleration = "{acc}"\n'
            + (TWO if obstacles else ""))
    return write_scenario(OUT, name, text)


def main():
    os.makedirs(OUT, exist_ok=True)
    accs = ["none", "heavy_ball", "nesterov"]
    files = [scenario(m, a, o) for o in (False, True) for m in (2, 4, 6, 8) for a in accs]
    res = subprocess.run([HSIM, "run", *files, "--no-log", "--json"], check=True,
                         capture_output=True, text=True).stdout
    runs = {r["name"]: r["outcome"] for r in map(json.loads, res.splitlines())}
    lines = ["| obstacles | m | " + " | ".join(f"{a}: first arrival (s), status" for a in accs) + " |",
             "|---|---|" + "---|" * len(accs)]
    for o in ("none", "two"):
        for m in (2, 4, 6, 8):
            cells = []
            for a in accs:
                r = runs[f"des_m{m}_{a}_{o}"]
                t = "never" if r["first_arrival"] is None else f"{r['first_arrival']:.2f}"
                cells.append(f"{t}, {r['status']}")
            lines.append(f"| {o} | {m} | " + " | ".join(cells) + " |")
    out = f"{OUT}/limit"
    subprocess.run([HSIM, "sweep", "sweeps/des_momentum_limit.toml", "--out", out],
                   check=True, stdout=subprocess.DEVNULL)
    lines += ["", "| acceleration | limit, line-holding reading (one obstacle on the axis) |", "|---|---|"]
    for r in csv.DictReader(open(f"{out}/limits.csv")):
        if r["result"] == "bracketed":
            lim = f"{float(r['lower']):.4g} to {float(r['upper']):.4g}"
        elif r["result"] == "above_high":
            lim = f"> {float(r['lower']):.4g}"
        else:
            lim = "fails even at epsilon = 0"
        lines.append(f"| {r['controller.acceleration'].strip(chr(34))} | {lim} |")
    write_between("momentum", lines)


if __name__ == "__main__":
    main()
