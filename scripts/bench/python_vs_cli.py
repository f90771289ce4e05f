"""A run from Python against the CLI's run of the same scenario (docs/python.md).

Times, alternated over ROUNDS rounds, the whole process `hsim run SCENARIO --no-log --threads 1`
and `hsim.run(SCENARIO)` (no log) inside one Python process, and prints the medians and their
ratio. Not a test: a figure for the docs.

    python3 scripts/bench/python_vs_cli.py [ROUNDS] [SCENARIO]

The CLI is HSIM_BIN, else target/release/hsim.
"""

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import hsim

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 9
    scenario = sys.argv[2] if len(sys.argv) > 2 else str(ROOT / "scenarios/pm_two_obstacles.toml")
    cli = os.environ.get("HSIM_BIN", str(ROOT / "target/release/hsim"))
    command = [cli, "run", scenario, "--no-log", "--threads", "1"]
    sc = hsim.load_scenario(scenario)
    hsim.run(sc)  # warm: page cache and the library loaded
    subprocess.run(command, check=True, capture_output=True)
    times = {"cli": [], "python": []}
    for _ in range(rounds):
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        times["cli"].append(time.perf_counter() - start)
        start = time.perf_counter()
        hsim.run(sc)
        times["python"].append(time.perf_counter() - start)
    cli_s, py_s = (statistics.median(times[k]) for k in ("cli", "python"))
    print(f"{Path(scenario).name}, {rounds} rounds alternated")
    print(f"  hsim run --no-log --threads 1 (whole process): median {cli_s:.3f} s")
    print(f"  hsim.run (Python, no log):                     median {py_s:.3f} s")
    print(f"  ratio python / cli: {py_s / cli_s:.3f}")


if __name__ == "__main__":
    main()
