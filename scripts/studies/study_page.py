"""What the study scripts of docs/open-questions.md share: writing a generated scenario, running
a sweep, summing up a cell of runs, and writing their tables into the page."""

import csv
import statistics
import subprocess

PAGE = "docs/open-questions.md"


def write_scenario(out, name, text):
    """Writes a generated scenario `text` to <out>/<name>.toml and returns its path."""
    path = f"{out}/{name}.toml"
    with open(path, "w") as f:
        f.write(text)
    return path


def write_between(tag, lines, page=PAGE):
    """Replaces the text between <!-- tag:begin --> and <!-- tag:end --> of `page` with `lines`,
    and prints them."""
    text = open(page).read()
    begin, end = f"<!-- {tag}:begin -->", f"<!-- {tag}:end -->"
    a, b = text.index(begin) + len(begin), text.index(end)
    open(page, "w").write(text[:a] + "\n" + "\n".join(lines) + "\n" + text[b:])
    print("\n".join(lines))


def sweep(hsim, name, out):
    """Runs sweeps/<name>.toml into <out>/<name> and returns its summary's rows. Never with
    --resume: a summary left by an earlier binary would be taken for this one's."""
    folder = f"{out}/{name}"
    subprocess.run([hsim, "sweep", f"sweeps/{name}.toml", "--out", folder],
                   check=True, stdout=subprocess.DEVNULL)
    return list(csv.DictReader(open(f"{folder}/summary.csv")))


def success_cell(rows):
    """'k/n (statuses of the failures), median first arrival' of a cell of summary rows."""
    ok = sum(r["success"] == "true" for r in rows)
    times = [float(r["first_arrival"]) for r in rows if r["first_arrival"]]
    med = f"{statistics.median(times):.0f} s" if times else "never"
    fails = sorted({r["status"] for r in rows if r["success"] != "true"})
    why = f" ({', '.join(fails)})" if fails else ""
    return f"{ok}/{len(rows)}{why}, {med}"
