#!/usr/bin/env python3
"""The studies of docs/fields.md, in the signal fields other than the quadratic: from which
starts each law reaches a plume's source (sweeps/fields_plume_*.toml); where it is trapped in
the weaker of two peaks, against the basins of the field's gradient flow
(sweeps/fields_two_peaks_*.toml); its tracking error against a moving source's speed
(sweeps/fields_moving_*.toml); and the plume read from a grid against the analytic plume, at
three grid spacings. Run from the repository root after `cargo build --release`:
python3 scripts/studies/fields.py (or `just fields`). Writes the tables between the
<!-- <tag>:begin --> and <!-- <tag>:end --> markers of docs/fields.md and the figures
docs/figures/fields_*.svg. Standard library only; every output is deterministic."""

import csv
import json
import math
import os
import subprocess
import sys

from study_page import sweep, write_between, write_scenario

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "fields"))
from plume_grid import concentration  # noqa: E402  (the dispersion model of the grid)

HSIM = os.environ.get("HSIM", "./target/release/hsim")
OUT = "out/fields"
PAGE = "docs/fields.md"
OBSTACLES = [((0.0, 0.428571428571), 0.1), ((1.75, 0.178571428571), 0.1)]
SOURCE = (3.0, 0.0)
LAWS = (("pm", "point mass"), ("nh", "unicycle"))
COLOURS = {"converged": "#2a9d3f", "not_converged": "#e08a1e", "collided": "#d62828",
           "diverged": "#7b2cbf", "error": "#555555"}


# ---------------------------------------------------------------- SVG by hand

def f2(v):
    """A coordinate as the SVG is written: two decimals, no "-0.00"."""
    s = f"{v:.2f}"
    return "0.00" if s == "-0.00" else s


class Panel:
    """A plot area of an SVG: world box (x0, x1, y0, y1) drawn into the pixel box (left, top,
    width, height), y up; the elements are appended to `out`."""

    def __init__(self, out, box, pix, log=False):
        self.out, self.box, self.pix, self.log = out, box, pix, log

    def p(self, x, y):
        (x0, x1, y0, y1), (l, t, w, h) = self.box, self.pix
        if self.log:
            x, y = math.log10(x), math.log10(y)
        return l + (x - x0) / (x1 - x0) * w, t + h - (y - y0) / (y1 - y0) * h

    def scale(self):
        (x0, x1, _, _), (_, _, w, _) = self.box, self.pix
        return w / (x1 - x0)

    def frame(self, title):
        l, t, w, h = self.pix
        self.out.append(f'<rect x="{f2(l)}" y="{f2(t)}" width="{f2(w)}" height="{f2(h)}" '
                        'fill="none" stroke="#333"/>')
        self.out.append(f'<text x="{f2(l + w / 2)}" y="{f2(t - 8)}" text-anchor="middle" '
                        f'font-size="14">{title}</text>')

    def disc(self, c, r, fill, stroke="none", width=1.0):
        x, y = self.p(*c)
        self.out.append(f'<circle cx="{f2(x)}" cy="{f2(y)}" r="{f2(r * self.scale())}" '
                        f'fill="{fill}" stroke="{stroke}" stroke-width="{width}"/>')

    def marker(self, c, colour, ring=None, size=5.0):
        x, y = self.p(*c)
        stroke = f' stroke="{ring}" stroke-width="2"' if ring else ""
        self.out.append(f'<circle cx="{f2(x)}" cy="{f2(y)}" r="{size}" fill="{colour}"{stroke}/>')

    def cross(self, c, colour, size=5.0):
        x, y = self.p(*c)
        self.out.append(f'<path d="M{f2(x - size)} {f2(y - size)}L{f2(x + size)} {f2(y + size)}'
                        f'M{f2(x - size)} {f2(y + size)}L{f2(x + size)} {f2(y - size)}" '
                        f'stroke="{colour}" stroke-width="2"/>')

    def star(self, c, colour="#000"):
        x, y = self.p(*c)
        pts = []
        for k in range(10):
            r = 8.0 if k % 2 == 0 else 3.5
            a = math.pi / 2 + k * math.pi / 5
            pts.append(f"{f2(x + r * math.cos(a))},{f2(y - r * math.sin(a))}")
        self.out.append(f'<polygon points="{" ".join(pts)}" fill="{colour}"/>')

    def segments(self, segs, colour, width=1.0, dash=None):
        if not segs:
            return
        d = "".join(f"M{f2(a[0])} {f2(a[1])}L{f2(b[0])} {f2(b[1])}"
                    for a, b in ((self.p(*s), self.p(*e)) for s, e in segs))
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.out.append(f'<path d="{d}" fill="none" stroke="{colour}" stroke-width="{width}"{extra}/>')

    def polyline(self, pts, colour, width=1.5, dash=None):
        d = " ".join(f"{f2(x)},{f2(y)}" for x, y in (self.p(*q) for q in pts))
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.out.append(f'<polyline points="{d}" fill="none" stroke="{colour}" '
                        f'stroke-width="{width}"{extra}/>')

    def text(self, c, s, size=11, anchor="start", colour="#000"):
        x, y = self.p(*c)
        self.out.append(f'<text x="{f2(x)}" y="{f2(y)}" font-size="{size}" '
                        f'text-anchor="{anchor}" fill="{colour}">{s}</text>')

    def axes(self, xticks, yticks, xlabel, ylabel, fmt="{:g}"):
        l, t, w, h = self.pix
        for v in xticks:
            x, _ = self.p(v, self.yref())
            self.out.append(f'<text x="{f2(x)}" y="{f2(t + h + 15)}" font-size="11" '
                            f'text-anchor="middle">{fmt.format(v)}</text>')
        for v in yticks:
            _, y = self.p(self.xref(), v)
            self.out.append(f'<text x="{f2(l - 5)}" y="{f2(y + 4)}" font-size="11" '
                            f'text-anchor="end">{fmt.format(v)}</text>')
        self.out.append(f'<text x="{f2(l + w / 2)}" y="{f2(t + h + 32)}" font-size="12" '
                        f'text-anchor="middle">{xlabel}</text>')
        self.out.append(f'<text x="{f2(l - 40)}" y="{f2(t + h / 2)}" font-size="12" '
                        f'text-anchor="middle" transform="rotate(-90 {f2(l - 40)} {f2(t + h / 2)})">'
                        f'{ylabel}</text>')

    def xref(self):
        return 10 ** self.box[0] if self.log else self.box[0]

    def yref(self):
        return 10 ** self.box[2] if self.log else self.box[2]


def write_svg(path, width, height, body):
    with open(path, "w") as f:
        f.write(f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
                f'viewBox="0 0 {width} {height}" font-family="sans-serif">\n'
                f'<rect width="{width}" height="{height}" fill="#fff"/>\n')
        f.write("\n".join(body) + "\n</svg>\n")
    print(f"wrote {path}")


def contours(fun, box, step, levels):
    """Marching squares: for each level, the segments of {fun = level} over `box` sampled at
    `step` (a list of (level, segments))."""
    x0, x1, y0, y1 = box
    nx, ny = round((x1 - x0) / step) + 1, round((y1 - y0) / step) + 1
    xs = [x0 + i * step for i in range(nx)]
    ys = [y0 + j * step for j in range(ny)]
    v = [[fun(x, y) for x in xs] for y in ys]
    result = []
    for lev in levels:
        segs = []
        for j in range(ny - 1):
            for i in range(nx - 1):
                corners = [(xs[i], ys[j], v[j][i]), (xs[i + 1], ys[j], v[j][i + 1]),
                           (xs[i + 1], ys[j + 1], v[j + 1][i + 1]), (xs[i], ys[j + 1], v[j + 1][i])]
                cuts = []
                for k in range(4):
                    (xa, ya, va), (xb, yb, vb) = corners[k], corners[(k + 1) % 4]
                    if (va < lev) != (vb < lev):
                        s = (lev - va) / (vb - va)
                        cuts.append((xa + s * (xb - xa), ya + s * (yb - ya)))
                if len(cuts) == 2:
                    segs.append((cuts[0], cuts[1]))
                elif len(cuts) == 4:
                    segs += [(cuts[0], cuts[1]), (cuts[2], cuts[3])]
        result.append((lev, segs))
    return result


def draw_world(panel, title):
    panel.frame(title)
    for c, r in OBSTACLES:
        panel.disc(c, r, "#9a9a9a")
    panel.star(SOURCE)


def legend(body, x, y, entries):
    for k, (colour, label, kind) in enumerate(entries):
        cy = y + 16 * k
        if kind == "cross":
            body.append(f'<path d="M{x - 4} {cy - 4}L{x + 4} {cy + 4}M{x - 4} {cy + 4}L{x + 4} {cy - 4}" '
                        f'stroke="{colour}" stroke-width="2"/>')
        elif kind == "ring":
            body.append(f'<circle cx="{x}" cy="{cy}" r="5" fill="#fff" stroke="{colour}" stroke-width="2"/>')
        elif kind == "line":
            body.append(f'<path d="M{x - 8} {cy}L{x + 8} {cy}" stroke="{colour}" stroke-width="1.5"/>')
        else:
            body.append(f'<circle cx="{x}" cy="{cy}" r="5" fill="{colour}"/>')
        body.append(f'<text x="{x + 12}" y="{cy + 4}" font-size="11">{label}</text>')


def status_mark(panel, start, status):
    if status == "collided":
        panel.cross(start, COLOURS["collided"])
    else:
        panel.marker(start, COLOURS.get(status, "#555"))


# ---------------------------------------------------------------- helpers

def start_of(row):
    return tuple(json.loads(row["vehicle.start"]))


def run_json(paths):
    """`hsim run --json --no-log` of scenario files: their outcomes, by run name."""
    res = subprocess.run([HSIM, "run", "--json", "--no-log", *paths], check=True,
                         capture_output=True, text=True)
    outs = [json.loads(line) for line in res.stdout.splitlines() if line.startswith("{")]
    return {o["name"]: o["outcome"] for o in outs}


def num(v, fmt="{:.4f}"):
    return fmt.format(float(v)) if v not in ("", None) else "-"


def grid_table(rows, cell):
    """A markdown table of the starts' grid: one row per x2 (top first), one column per x1."""
    starts = {start_of(r): r for r in rows}
    xs = sorted({s[0] for s in starts})
    ys = sorted({s[1] for s in starts}, reverse=True)
    lines = ["| x2 \\ x1 | " + " | ".join(f"{x:g}" for x in xs) + " |",
             "|---|" + "---|" * len(xs)]
    for y in ys:
        cells = [cell(starts[(x, y)]) if (x, y) in starts else "(obstacle)" for x in xs]
        lines.append(f"| {y:g} | " + " | ".join(cells) + " |")
    return lines


# ---------------------------------------------------------------- 1. plume

def plume_c(x, y):
    """The concentration of the plume of scenarios/pm_plume.toml (docs/model.md (2.6))."""
    return concentration(x, y, SOURCE, 30.0, 0.5, math.pi, 0.1, 0.05)


def plume_figure(results):
    box = (-1.4, 3.4, -1.5, 1.5)
    levels = [100.0 / 2 ** k for k in range(7)]
    iso = contours(plume_c, box, 0.04, levels)
    body, w = [], 430
    for k, (law, label) in enumerate(LAWS):
        panel = Panel(body, box, (60 + k * (w + 75), 40, w, w * 3.0 / 4.8))
        for lev, segs in iso:
            panel.segments(segs, "#6fa8dc", 0.8)
        draw_world(panel, f"{label}: {sum(r['status'] == 'converged' for r in results[law])}"
                          f"/{len(results[law])} starts reach the source")
        for r in results[law]:
            status_mark(panel, start_of(r), r["status"])
        panel.text((3.3, -1.4), "wind: toward -x1", anchor="end", colour="#3d6f9e")
        panel.axes([-1, 0, 1, 2, 3], [-1, 0, 1], "x1 (m)", "x2 (m)")
    legend(body, 60, 360, [(COLOURS["converged"], "converged", "dot"),
                           (COLOURS["not_converged"], "not converged at t_final", "dot"),
                           (COLOURS["collided"], "collided", "cross"),
                           ("#6fa8dc", "plume concentration c = 100, 50, 25, ... 1.6", "line")])
    write_svg("docs/figures/fields_plume.svg", 2 * w + 150, 430, body)


def plume_study():
    results = {law: sweep(HSIM, f"fields_plume_{law}", OUT) for law, _ in LAWS}
    lines = ["| law | horizon | starts | converged | mean first arrival | slowest arrival | "
             "least clearance | not converged / collided |", "|---|---|---|---|---|---|---|---|"]
    for law, label in LAWS:
        rows = results[law]
        ok = [r for r in rows if r["status"] == "converged"]
        times = [float(r["first_arrival"]) for r in ok]
        bad = [r for r in rows if r["status"] != "converged"]
        badtxt = ", ".join(f"({s[0]:g}, {s[1]:g}) {r['status']}" for r, s in
                           ((r, start_of(r)) for r in bad)) or "none"
        lines.append(f"| {label} | {float(rows[0]['t_end']):g} s | {len(rows)} | "
                     f"{len(ok)} ({100 * len(ok) / len(rows):.0f} %) | "
                     f"{sum(times) / len(times):.0f} s | {max(times):.0f} s | "
                     f"{min(float(r['min_clearance']) for r in rows):.3f} m | {badtxt} |")
    for law, label in LAWS:
        lines += ["", f"First arrival (s) of the {label} from each start (status where it does "
                  "not converge):", ""]
        lines += grid_table(results[law], lambda r: f"{float(r['first_arrival']):.0f}"
                            if r["status"] == "converged" else f"**{r['status']}**")
    write_between("plume", lines, PAGE)
    plume_figure(results)


# ---------------------------------------------------------------- 2. two peaks

# The field of sweeps/fields_two_peaks_*.toml: (centre, amplitude A_k, width s_k) (docs/model.md (2.7)).
PEAKS = [((3.0, 0.0), 9.0, 2.0), ((1.0, 0.9), 2.0, 0.3)]


def mixture_j(x, y, peaks=PEAKS):
    return sum(a * (1 - math.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2) / (2 * s * s)))
               for c, a, s in peaks)


def mixture_grad(x, y, peaks=PEAKS):
    gx = gy = 0.0
    for c, a, s in peaks:
        dx, dy = x - c[0], y - c[1]
        e = a / (s * s) * math.exp(-(dx * dx + dy * dy) / (2 * s * s))
        gx, gy = gx + e * dx, gy + e * dy
    return gx, gy


def gradient_flow(x, y, peaks=PEAKS):
    """Where dx/dt = -grad J from (x, y) ends: explicit Euler with steps of at most 0.01 m."""
    for _ in range(100000):
        gx, gy = mixture_grad(x, y, peaks)
        n = math.hypot(gx, gy)
        if n < 1e-10:
            break
        h = min(0.01 / n, 0.05)
        x, y = x - h * gx, y - h * gy
    return x, y


WEAK_MIN = gradient_flow(*PEAKS[1][0])


def basin(x, y):
    """'strong' or 'weak': the minimum the gradient flow from (x, y) reaches."""
    e = gradient_flow(x, y)
    return "weak" if math.dist(e, WEAK_MIN) < math.dist(e, SOURCE) else "strong"


def weak_pass(law, rows):
    """Reruns the starts of `rows` that did not reach the strong peak with the distance
    measured to the weak minimum (signal.target: the field is the same) and returns their
    rows by start."""
    text = open(f"sweeps/fields_two_peaks_{law}.toml").read()
    starts = [start_of(r) for r in rows if r["status"] != "converged"]
    if not starts:
        return {}
    target = f"[{WEAK_MIN[0]:.6f}, {WEAK_MIN[1]:.6f}]"
    for old, new in (('base = "../', 'base = "../../'), ("#:schema ../", "#:schema ../../"),
                     (f'name = "fields_two_peaks_{law}"', f'name = "fields_two_peaks_{law}_weak"')):
        text = text.replace(old, new)
    if law == "nh":
        text = text.replace('"signal" = { kind = "mixture", ',
                            f'"signal" = {{ kind = "mixture", target = {target}, ')
    else:
        text = text.replace("[set]\n", f'[set]\n"signal.target" = {target}\n')
    text = text[:text.index("values = [")] + "values = [" + ", ".join(
        f"[{x:g}, {y:g}]" for x, y in starts) + "]\n"
    path = write_scenario(OUT, f"fields_two_peaks_{law}_weak", text)
    folder = f"{OUT}/fields_two_peaks_{law}_weak"
    subprocess.run([HSIM, "sweep", path, "--out", folder], check=True, stdout=subprocess.DEVNULL)
    return {start_of(r): r for r in csv.DictReader(open(f"{folder}/summary.csv"))}


def least_weak_amplitude():
    """The weak peak's smallest amplitude (to 0.001) for which J has a minimum near it."""
    lo, hi = 1.0, 2.0
    while hi - lo > 0.001:
        mid = 0.5 * (lo + hi)
        peaks = [PEAKS[0], (PEAKS[1][0], mid, PEAKS[1][2])]
        end = gradient_flow(*PEAKS[1][0], peaks)
        lo, hi = (lo, mid) if math.dist(end, PEAKS[1][0]) < 0.5 else (mid, hi)
    return hi


def classify(rows, weak):
    """Each start's end: 'strong' (within tolerance of the source), 'weak' (of the weak
    minimum), or the status of a run that ends at neither."""
    out = {}
    for r in rows:
        s = start_of(r)
        if r["status"] == "converged":
            out[s] = "strong"
        elif s in weak and weak[s]["status"] == "converged":
            out[s] = "weak"
        else:
            out[s] = "elsewhere"
    return out


PEAK_COLOURS = {"strong": "#2a9d3f", "weak": "#1f6fd1", "elsewhere": "#e08a1e"}


def peaks_figure(classes, flows):
    box = (-1.4, 3.4, -0.9, 2.1)
    iso = contours(mixture_j, box, 0.04, [1, 2, 3, 4, 5, 6, 7, 8])
    edge = contours(lambda x, y: 1.0 if basin(x, y) == "weak" else 0.0, box, 0.05, [0.5])[0][1]
    body, w = [], 430
    for k, (law, label) in enumerate(LAWS):
        cl = classes[law]
        agree = sum(cl[s] == flows[s] for s in cl)
        panel = Panel(body, box, (60 + k * (w + 75), 40, w, w * 3.0 / 4.8))
        for _, segs in iso:
            panel.segments(segs, "#b7cde8", 0.8)
        panel.segments(edge, "#1f6fd1", 2.0)
        draw_world(panel, f"{label}: the basin agrees at {agree}/{len(cl)} starts")
        panel.star(WEAK_MIN, "#1f6fd1")
        for s, c in cl.items():
            panel.marker(s, PEAK_COLOURS[c], ring=None if c == flows[s] else "#000", size=5.5)
        panel.text((-1.3, 1.95), "weak basin", colour="#1f6fd1")
        panel.axes([-1, 0, 1, 2, 3], [-0.5, 0, 0.5, 1, 1.5, 2], "x1 (m)", "x2 (m)")
    legend(body, 60, 360, [(PEAK_COLOURS["strong"], "ends at the strong peak (3, 0)", "dot"),
                           (PEAK_COLOURS["weak"], "ends at the weak minimum", "dot"),
                           (PEAK_COLOURS["elsewhere"], "ends at neither", "dot"),
                           ("#000", "black ring: not where the gradient flow from the start ends", "ring"),
                           ("#1f6fd1", "edge of the weak peak's basin of dx/dt = -grad J", "line")])
    write_svg("docs/figures/fields_two_peaks.svg", 2 * w + 150, 450, body)


def peaks_study():
    flows, classes, rows = {}, {}, {}
    for law, _ in LAWS:
        rows[law] = sweep(HSIM, f"fields_two_peaks_{law}", OUT)
        classes[law] = classify(rows[law], weak_pass(law, rows[law]))
        for s in classes[law]:
            flows.setdefault(s, basin(*s))
    nweak = sum(v == "weak" for v in flows.values())
    lines = [f"The weak minimum lies at ({WEAK_MIN[0]:.3f}, {WEAK_MIN[1]:.3f}); the gradient flow "
             f"takes {nweak} of the {len(flows)} starts to it and the other {len(flows) - nweak} "
             "to the source. With the weak peak's amplitude below "
             f"{least_weak_amplitude():.3f} J has no minimum near it: "
             "the strong peak's slope there exceeds the weak peak's steepest.", "",
             "| law | at the strong peak | at the weak minimum | elsewhere | agrees with the basin "
             "| strong-basin starts trapped | weak-basin starts that escape |",
             "|---|---|---|---|---|---|---|"]
    for law, label in LAWS:
        cl = classes[law]
        n = {c: sum(v == c for v in cl.values()) for c in PEAK_COLOURS}
        agree = sum(cl[s] == flows[s] for s in cl)
        trapped = [s for s in cl if flows[s] == "strong" and cl[s] != "strong"]
        escaped = [s for s in cl if flows[s] == "weak" and cl[s] == "strong"]
        fmt = lambda ss: ", ".join(f"({x:g}, {y:g})" for x, y in ss) or "none"  # noqa: E731
        lines.append(f"| {label} | {n['strong']} | {n['weak']} | {n['elsewhere']} | "
                     f"{agree}/{len(cl)} | {fmt(trapped)} | {fmt(escaped)} |")
    for law, label in LAWS:
        lines += ["", f"Where the {label} ends from each start (S strong peak, W weak minimum, "
                  "E neither; the gradient flow's end after the slash):", ""]
        lines += grid_table(rows[law], lambda r: ("S", "W", "E")[
            ("strong", "weak", "elsewhere").index(classes[law][start_of(r)])]
            + "/" + flows[start_of(r)][0].upper())
    write_between("peaks", lines, PAGE)
    peaks_figure(classes, flows)


# ---------------------------------------------------------------- 3. moving source

RADIUS, K_BAR = 0.3, 0.002   # the orbit's radius (m); the averaged descent rate k (1/s)


def predicted_lag(v):
    """The averaged law's steady lag behind a source circling at speed v: x' = -2 k (x - x*)
    in the frame turning with the source gives |e| = v / sqrt((2k)^2 + w^2), w = v / R."""
    return v / math.hypot(2 * K_BAR, v / RADIUS)


def moving_figure(results):
    body = []
    panel = Panel(body, (-4.2, -1.8, -2.2, 0.0), (80, 40, 520, 320), log=True)
    panel.frame("tracking error against the source's speed (orbit of 0.3 m)")
    vs = [10 ** (-4.2 + k * 0.02) for k in range(121)]
    panel.polyline([(v, predicted_lag(v)) for v in vs], "#777", 1.2, dash="5 3")
    panel.polyline([(vs[0], RADIUS), (vs[-1], RADIUS)], "#bbb", 1.0, dash="2 3")
    for (law, _), colour in zip(LAWS, ("#1f6fd1", "#d62828")):
        pts = [(float(r["signal.motion.rate"]) * RADIUS, float(r["final_distance"]))
               for r in results[law] if r["final_distance"]]
        panel.polyline(pts, colour, 1.5)
        for p in pts:
            panel.marker(p, colour, size=3.5)
    for e in range(-4, -1):
        x, _ = panel.p(10 ** e, 1)
        body.append(f'<text x="{f2(x)}" y="375" font-size="11" text-anchor="middle">1e{e}</text>')
    for e in (-2, -1, 0):
        _, y = panel.p(1e-4, 10 ** e)
        body.append(f'<text x="75" y="{f2(y + 4)}" font-size="11" text-anchor="end">1e{e}</text>')
    body.append('<text x="340" y="392" font-size="12" text-anchor="middle">source speed (m/s)</text>')
    body.append('<text x="30" y="200" font-size="12" text-anchor="middle" '
                'transform="rotate(-90 30 200)">mean distance to the source (m)</text>')
    legend(body, 100, 60, [("#1f6fd1", "point mass", "line"), ("#d62828", "unicycle", "line"),
                           ("#777", "averaged law: v / sqrt((2k)^2 + (v/R)^2)", "line"),
                           ("#bbb", "the orbit's radius", "line")])
    write_svg("docs/figures/fields_moving.svg", 640, 410, body)


def moving_study():
    results = {law: sweep(HSIM, f"fields_moving_{law}", OUT) for law, _ in LAWS}
    lines = ["| source speed (m/s) | rate (rad/s) | point mass | unicycle | averaged law |",
             "|---|---|---|---|---|"]
    for pm, nh in zip(results["pm"], results["nh"]):
        rate = float(pm["signal.motion.rate"])
        cell = lambda r: (num(r["final_distance"], "{:.4f}")  # noqa: E731
                          + ("" if r["status"] in ("converged", "not_converged")
                             else f" ({r['status']})"))
        lines.append(f"| {rate * RADIUS:.2e} | {rate:.2e} | {cell(pm)} | {cell(nh)} | "
                     f"{predicted_lag(rate * RADIUS):.4f} |")
    write_between("moving", lines, PAGE)
    moving_figure(results)


# ---------------------------------------------------------------- 4. measured-style grid

def coarse_scenario(spacing):
    """pm_grid_field.toml on a grid of `spacing` m written by scripts/fields/plume_grid.py into
    out/fields/ beside the copy."""
    tag = f"{spacing:g}".replace(".", "p")
    csv_name = f"plume_{tag}.csv"
    subprocess.run([sys.executable, "scripts/fields/plume_grid.py", "--spacing", str(spacing),
                    "--out", f"{OUT}/{csv_name}"], check=True)
    text = open("scenarios/pm_grid_field.toml").read()
    for old, new in (('name = "pm_grid_field"', f'name = "pm_grid_{tag}"'),
                     ('file = "fields/plume.csv"', f'file = "{csv_name}"'),
                     ("spacing = [0.025, 0.025]", f"spacing = [{spacing}, {spacing}]"),
                     ("#:schema ../docs/", "#:schema ../../docs/")):
        assert old in text, old
        text = text.replace(old, new)
    return write_scenario(OUT, f"pm_grid_{tag}", text)


def grid_study():
    runs = [("analytic plume (pm_plume)", "scenarios/pm_plume.toml", "pm_plume"),
            ("grid, 0.025 m (pm_grid_field)", "scenarios/pm_grid_field.toml", "pm_grid_field")]
    for h in (0.05, 0.1):
        runs.append((f"grid, {h:g} m", coarse_scenario(h), f"pm_grid_{h:g}".replace(".", "p")))
    outs = run_json([p for _, p, _ in runs])
    ref = outs["pm_plume"]
    lines = ["| signal | status | final distance (m) | first arrival (s) | least clearance (m) | "
             "jumps | final distance - analytic | first arrival - analytic | clearance - analytic |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label, _, name in runs:
        o = outs[name]
        d = [o[k] - ref[k] for k in ("final_distance", "first_arrival", "min_clearance")]
        jumps = sum(o["jumps"].values())
        lines.append(f"| {label} | {o['status']} | {o['final_distance']:.5f} | "
                     f"{o['first_arrival']:.2f} | {o['min_clearance']:.5f} | {jumps} | "
                     f"{d[0]:+.1e} | {d[1]:+.2f} | {d[2]:+.1e} |")
    write_between("grid", lines, PAGE)
    subprocess.run([HSIM, "plot", *[p for _, p, _ in runs], "-o", "docs/figures/fields_grid.svg",
                    "--out", f"{OUT}/logs", "--title",
                    "the plume analytic and read from grids of 0.025, 0.05 and 0.1 m"],
                   check=True, stdout=subprocess.DEVNULL)


def main():
    os.makedirs(OUT, exist_ok=True)
    studies = {"plume": plume_study, "grid": grid_study, "peaks": peaks_study,
               "moving": moving_study}
    for name in sys.argv[1:] or studies:
        studies[name]()


if __name__ == "__main__":
    main()
