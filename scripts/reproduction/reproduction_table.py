#!/usr/bin/env python3
"""From the outcomes of `hsim run scenarios/thesis/*.toml --json`, write the expectations of the
regression test and the generated outcome table of docs/reproduction.md (between the markers
<!-- outcomes:begin --> and <!-- outcomes:end -->).

usage: reproduction_table.py OUTCOMES.jsonl EXPECTATIONS.json REPRODUCTION.md
"""

import json
import sys

BEGIN, END = "<!-- outcomes:begin -->", "<!-- outcomes:end -->"


def main():
    outcomes_path, expectations_path, doc_path = sys.argv[1:4]
    runs = [json.loads(l) for l in open(outcomes_path) if l.strip()]
    runs.sort(key=lambda r: r["name"])
    expectations = {}
    rows = [
        "| study | status | final distance | min clearance | D1a | D1b | D2 | D3 | first arrival (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        o = r["outcome"]
        fd, cl = o["final_distance"], o["min_clearance"]
        expectations[r["name"]] = {
            "status": o["status"],
            "final_distance": fd,
            # Bounds: 0.005 + 5 % of the value, and 0.005 for the clearance.
            "final_distance_tolerance": 0.005 + 0.05 * fd,
            "min_clearance": cl,
            "min_clearance_tolerance": 0.005,
        }
        j = o["jumps"]
        arrival = "never" if o["first_arrival"] is None else f"{o['first_arrival']:.1f}"
        clearance = "-" if cl is None else f"{cl:.4f}"
        rows.append(
            f"| {r['name']} | {o['status']} | {fd:.6f} | {clearance} | {j['d1a']} | {j['d1b']} | {j['d2']} | {j['d3']} | {arrival} |"
        )
    with open(expectations_path, "w") as f:
        json.dump(expectations, f, indent=2, sort_keys=True)
        f.write("\n")
    doc = open(doc_path).read()
    a, b = doc.index(BEGIN) + len(BEGIN), doc.index(END)
    doc = doc[:a] + "\n" + "\n".join(rows) + "\n" + doc[b:]
    open(doc_path, "w").write(doc)
    print(f"{len(runs)} studies -> {expectations_path}, {doc_path}")


if __name__ == "__main__":
    main()
