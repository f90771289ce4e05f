"""hsim from Python (docs/python.md): the thesis's perturbation-limit search, and the smooth
and hybrid laws under the same adversarial signal, drawn with Matplotlib on one figure.

    python examples/python_limits.py            # the shipped sweep, the full horizons
    HSIM_EXAMPLE_COARSE=1 python examples/python_limits.py   # a small sweep, short runs (CI)

Writes out/python_limits.png.
"""

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt

import hsim

ROOT = Path(__file__).resolve().parents[1]
COARSE = os.environ.get("HSIM_EXAMPLE_COARSE") == "1"


def limit_search():
    """The limit search on epsilon: every run's row, and the bracket of the limit."""
    name = "ci_limit.toml" if COARSE else "pm_eps_limit_one_obstacle.toml"
    result = hsim.sweep(ROOT / "sweeps" / name)
    print(result.report, end="")
    return result


def smooth_and_hybrid():
    """The smooth baseline and the hybrid law past the same obstacle, with epsilon = 0.02."""
    runs = {}
    for law in ("smooth", "hybrid"):
        s = hsim.load_scenario(str(ROOT / "scenarios" / f"smooth_vs_hybrid_{law}.toml"))
        if COARSE:
            s = s.set("t_final", 300.0)
        runs[law] = hsim.run(s, rate=20.0, trajectory=True)
        print(f"{law}: {runs[law].outcome['status']}, "
              f"final distance {runs[law].outcome['final_distance']:.4f} m")
    return runs


def draw(result, runs, path: Path):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    rows = result.rows
    eps = rows["perturbation.epsilon"]
    left.scatter(eps, rows["final_distance"], c=rows["success"].map({True: "tab:green",
                 False: "tab:red"}), s=18)
    for _, lim in result.limits.iterrows():
        left.axvspan(lim["lower"], lim["upper"], color="tab:blue", alpha=0.25)
    left.set_xlabel("perturbation.epsilon")
    left.set_ylabel("final distance to the source (m)")
    left.set_yscale("log")
    left.set_title("limit search: green passes, red fails; blue: the limit's bracket")
    for law, colour in (("smooth", "tab:orange"), ("hybrid", "tab:blue")):
        t = runs[law].trajectory
        right.plot(t.x, t.y, color=colour, lw=1, label=f"{law}: {runs[law].outcome['status']}")
    right.set_aspect("equal")
    right.set_xlabel("x (m)")
    right.set_ylabel("y (m)")
    right.legend(loc="best")
    right.set_title("smooth vs hybrid, epsilon = 0.02")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    print(f"-> {path}")


if __name__ == "__main__":
    draw(limit_search(), smooth_and_hybrid(), ROOT / "out" / "python_limits.png")
