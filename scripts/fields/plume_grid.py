#!/usr/bin/env python3
"""Writes a plume's concentration on a regular grid, as a measured or modelled field would be
stored, for the `grid` signal (docs/model.md §2.3, (2.8)); the grid of scenarios/pm_grid_field.toml.

The dispersion model is the steady plume of a point source in a uniform wind, the solution of
the two-dimensional advection-diffusion equation (docs/model.md (2.6)):

    c(x) = Q / (2 pi K) exp(u xi / (2K)) K0(u rho / (2K)),  rho = sqrt(|x - s|^2 + r0^2),

with K0 by the polynomial approximations 9.8.1, 9.8.5 and 9.8.6 of Abramowitz and Stegun. This
script is independent of hsim's own code for the plume: reading its output back through `grid`
gives the run of the analytic `plume` to the interpolation's accuracy (docs/fields.md).

    python3 scripts/fields/plume_grid.py [--spacing 0.025] [--out scenarios/fields/plume.csv]
"""

import argparse
import math


def k0_scaled(z):
    """exp(z) K0(z), z > 0."""
    if z <= 2.0:
        h = 0.25 * z * z
        t = (z / 3.75) ** 2
        i0 = 1 + t * (3.5156229 + t * (3.0899424 + t * (1.2067492 + t * (
            0.2659732 + t * (0.0360768 + t * 0.0045813)))))
        p = -0.57721566 + h * (0.42278420 + h * (0.23069756 + h * (0.03488590 + h * (
            0.00262698 + h * (0.00010750 + h * 0.0000074)))))
        return (-math.log(0.5 * z) * i0 + p) * math.exp(z)
    y = 2.0 / z
    p = 1.25331414 + y * (-0.07832358 + y * (0.02189568 + y * (-0.01062446 + y * (
        0.00587872 + y * (-0.00251540 + y * 0.00053208)))))
    return p / math.sqrt(z)


def concentration(x1, x2, source, rate, speed, direction, diffusivity, radius):
    a = speed / (2.0 * diffusivity)
    d1, d2 = x1 - source[0], x2 - source[1]
    xi = d1 * math.cos(direction) + d2 * math.sin(direction)
    rho = math.sqrt(d1 * d1 + d2 * d2 + radius * radius)
    return rate / (2 * math.pi * diffusivity) * math.exp(a * (xi - rho)) * k0_scaled(a * rho)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spacing", type=float, default=0.025, help="node spacing, m")
    ap.add_argument("--out", default="scenarios/fields/plume.csv")
    args = ap.parse_args()
    # The plume of scenarios/pm_plume.toml.
    source, rate, speed, direction, k, r0 = (3.0, 0.0), 30.0, 0.5, math.pi, 0.1, 0.05
    lo, hi = (-1.0, -1.5), (4.0, 1.5)
    nx = round((hi[0] - lo[0]) / args.spacing) + 1
    ny = round((hi[1] - lo[1]) / args.spacing) + 1
    with open(args.out, "w") as f:
        f.write(f"# Plume concentration: source {list(source)}, Q = {rate}, u = {speed} m/s toward "
                f"{direction:.6f} rad, K = {k} m^2/s, r0 = {r0} m\n")
        f.write(f"# {ny} rows (x2 from {lo[1]}) x {nx} columns (x1 from {lo[0]}), "
                f"spacing {args.spacing} m; written by scripts/fields/plume_grid.py\n")
        for j in range(ny):
            x2 = lo[1] + j * args.spacing
            row = (concentration(lo[0] + i * args.spacing, x2, source, rate, speed, direction,
                                 k, r0) for i in range(nx))
            f.write(",".join(f"{c:.9g}" for c in row) + "\n")


if __name__ == "__main__":
    main()
