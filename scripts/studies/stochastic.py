#!/usr/bin/env python3
"""The stochastic-dither study of docs/open-questions.md: the point mass and the unicycle with the
phase w t + sigma B(t) (docs/model.md §6.6) past the two obstacles of the thesis and under the
line-holding perturbation, five seeds per sigma (sweeps/stochastic_pm.toml,
sweeps/stochastic_nh.toml, sweeps/stochastic_line_pm.toml, sweeps/stochastic_line_nh.toml); and the paths of the deterministic
and a stochastic run drawn together. Run from the repository root after `cargo build --release`:
python3 scripts/studies/stochastic.py. Writes the table between the <!-- stochastic:begin --> and
<!-- stochastic:end --> markers of docs/open-questions.md and the figures
docs/figures/stochastic_pm.svg and docs/figures/stochastic_nh.svg."""

import os
import subprocess

from study_page import success_cell, sweep, write_between, write_scenario

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/stochastic"
CASES = [("stochastic_pm", "point mass, two obstacles"),
         ("stochastic_nh", "unicycle, two obstacles"),
         ("stochastic_line_pm", "point mass, line-holding perturbation at epsilon = 0.1"),
         ("stochastic_line_nh", "unicycle, line-holding perturbation at epsilon = 0.1")]


def figure(base, sigma, out, title):
    """The base scenario and the same with phase noise sigma (seed 1), drawn together."""
    text = open(f"scenarios/{base}.toml").read().replace("#:schema ../docs/", "#:schema ../../docs/")
    name = f"{base}_sigma{sigma:g}"
    noisy = text.replace(f'name = "{base}"', f'name = "{name}"')
    noisy += f"\n[dither]\nphase_noise = {sigma}\nseed = 1\n"
    path = write_scenario(OUT, name, noisy)
    subprocess.run([HSIM, "plot", f"scenarios/{base}.toml", path, "-o", out, "--title", title],
                   check=True, stdout=subprocess.DEVNULL)


def main():
    os.makedirs(OUT, exist_ok=True)
    results = {name: sweep(HSIM, name, OUT) for name, _ in CASES}
    sigmas = sorted({float(r["dither.phase_noise"]) for r in results[CASES[0][0]]})
    lines = ["| sigma (rad/sqrt(s)) | phase spread a period (rad) | "
             + " | ".join(f"{label}: success, median first arrival" for _, label in CASES) + " |",
             "|---|---|" + "---|" * len(CASES)]
    for s in sigmas:
        cells = [success_cell([r for r in results[name] if float(r["dither.phase_noise"]) == s])
                 for name, _ in CASES]
        spread = s * (2 * 3.141592653589793 / 1000) ** 0.5
        lines.append(f"| {s:g} | {spread:.2g} | " + " | ".join(cells) + " |")
    lines += ["", "Five seeds a cell (sigma = 0 is the sinusoid, the same run five times); success is "
              "convergence without collision."]
    figure("pm_two_obstacles", 3000.0, "docs/figures/stochastic_pm.svg",
           "point mass: sinusoidal dither and a Brownian phase (sigma = 3000, seed 1)")
    figure("nh_two_obstacles", 3000.0, "docs/figures/stochastic_nh.svg",
           "unicycle: sinusoidal dither and a Brownian phase (sigma = 3000, seed 1)")
    write_between("stochastic", lines)


if __name__ == "__main__":
    main()
