#!/usr/bin/env python3
"""Compare two sweep summaries (CSV) row for row, ignoring the wall time. Exit 1 if they differ."""

import csv
import sys


def rows(path):
    with open(path, newline="") as f:
        r = list(csv.DictReader(f))
    for row in r:
        row.pop("wall_seconds", None)
    return r


def main():
    if len(sys.argv) != 3:
        raise SystemExit("usage: compare_summaries.py A.csv B.csv")
    a, b = rows(sys.argv[1]), rows(sys.argv[2])
    if len(a) != len(b):
        raise SystemExit(f"{len(a)} rows against {len(b)}")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            raise SystemExit(f"row {i} differs:\n  {x}\n  {y}")
    print(f"{len(a)} rows equal (wall time aside)")


if __name__ == "__main__":
    main()
