#!/usr/bin/env python3
"""Writes scenarios/thesis/*.toml, one file per numerical study of the thesis (chapter 5 and
appendix A), named after its figure. Run from the repository root; the files are committed, so
this is needed only to change the list. Obstacle positions the thesis does not give are chosen
on the straight path from the start (-0.5, 0.5) to the source (3, 0), as stated in each file."""

import os

HERE = "scenarios/thesis"

# Points on the straight segment from (-0.5, 0.5) to (3, 0): y = 0.5 - (x + 0.5) / 7.
def on_path(x):
    return (x, round(0.5 - (x + 0.5) / 7.0, 6))

TWO = [(0.0, 0.428571), (1.75, 0.178571)]            # docs/model.md §2
ON_AXIS = [(1.0, 0.0), (2.0, 0.0)]                    # two obstacles on the line x2 = 0
OBSTACLE_SETS = {
    0: [],
    1: [on_path(0.8)],
    2: TWO,
    3: [on_path(0.0), on_path(0.9), on_path(1.8)],
    4: [on_path(0.0), on_path(0.8), on_path(1.6), on_path(2.4)],
    7: [on_path(-0.1), on_path(0.3), on_path(0.7), on_path(1.1), on_path(1.5), on_path(1.9), on_path(2.3)],
}

ESC_PM = """[vehicle]
kind = "point_mass"
start = {start}

[controller]
kind = "hybrid_esc"             # Table A.1 gains: w = 1000, wbar = 1, a = 0.01, k = 0.002
"""

ESC_NH = """[vehicle]
kind = "unicycle"               # docs/model.md §6.2 (the printed law cannot be decoded)
start = {start}
heading = 0.1

[controller]
kind = "hybrid_esc"             # w = 1000, a = 0.01, c_g = 0.8, h = 1, k1 = 8
"""

DES = """[vehicle]
kind = "point_mass"
start = {start}

[controller]
kind = "des"                    # kappa = 5, gamma = 20, alpha1 = alpha2 = 1, basis scale r_ns / sqrt(2)
order = {order}
"""


# The readings of the thesis's perturbation (docs/model.md §5).
READINGS = {
    "per_axis": "the printed band (docs/model.md (5.1)) around (0.6, 0), entering the velocity",
    "line": "the line-holding signal (docs/model.md (5.3)) on x2, entering the velocity",
}


def scenario(name, title, law, t_final, obstacles, epsilon=0.0, start=(-0.5, 0.5), order=2, note="",
             shape="per_axis", c_g=None, gamma=None):
    body = {"pm": ESC_PM, "nh": ESC_NH, "des": DES}[law].format(start=list(start), order=order)
    if c_g is not None:
        body = body.replace("c_g = 0.8,", f"c_g = {c_g},") + f"c_g = {c_g}                     # the fast-descent unicycle (docs/model.md §6.2)\n"
    if gamma is not None:
        body = body.replace("gamma = 20,", f"gamma = {gamma},") + f"gamma = {gamma}                 # estimator fast against kappa (docs/model.md §6.3)\n"
    obs = "".join(
        f"\n[[obstacles]]\ncenter = [{x}, {y}]\nradius = 0.1\n" for (x, y) in obstacles
    )
    if not obstacles:
        obs = "\n# No obstacles.\n"
    text = f"""#:schema ../../docs/schemas/scenario.schema.json
# {title}
# Study of the thesis reproduced by hsim (docs/reproduction.md).{(chr(10) + '# ' + note) if note else ''}

name = "{name}"
t_final = {t_final}

{body}
[signal]
kind = "quadratic"
target = [3.0, 0.0]
{obs}
[perturbation]
epsilon = {epsilon}                  # {READINGS[shape]}
{f'shape = "{shape}"' + chr(10) if shape != "per_axis" else ""}"""
    with open(os.path.join(HERE, f"{name}.toml"), "w") as f:
        f.write(text)


def main():
    os.makedirs(HERE, exist_ok=True)
    one_axis = [(1.0, 0.0)]
    s = scenario
    # Point mass, section 5.2.1.
    s("fig5_5a_pm_no_obstacle", "Fig. 5.5a: point mass, no obstacle", "pm", 1500.0, [])
    s("fig5_5b_pm_one_obstacle", "Fig. 5.5b: point mass, one obstacle at (1, 0)", "pm", 2500.0, one_axis,
      start=(-0.5, 0.1), note="Start (-0.5, 0.1) so that the obstacle at (1, 0) lies in the path.")
    s("fig5_6_pm_multiple_obstacles", "Fig. 5.6: point mass, multiple obstacles, with the jump plot", "pm", 2500.0,
      OBSTACLE_SETS[4], note="Four obstacles on the straight path (positions chosen; the thesis gives none).")
    s("fig5_7_pm_eps0.1_multiple_obstacles", "Fig. 5.7: point mass, multiple obstacles, epsilon = 0.1", "pm", 2500.0,
      OBSTACLE_SETS[4], epsilon=0.1)
    s("fig5_8a_pm_eps0.33_no_obstacle", "Fig. 5.8a: point mass, no obstacle, epsilon = 0.33", "pm", 2500.0, [], epsilon=0.33)
    s("fig5_8b_pm_eps0.33_one_obstacle", "Fig. 5.8b: point mass, one obstacle, epsilon = 0.33", "pm", 2500.0, one_axis,
      epsilon=0.33, start=(-0.5, 0.1))
    # The same studies under the line-holding reading, on the axis through the obstacle, where
    # that signal acts (docs/reproduction.md, "Perturbation limits").
    on_axis = (-0.5, 0.0)
    why = ("Line-holding reading (docs/model.md (5.3)), the closest to the thesis's limits; start on "
           "the line through the obstacles, where it acts.")
    s("fig5_7_line_pm_eps0.1_two_obstacles", "Fig. 5.7 (line reading): point mass, two obstacles on the axis, epsilon = 0.1",
      "pm", 2500.0, ON_AXIS, epsilon=0.1, start=on_axis, shape="line", note=why)
    s("fig5_8a_line_pm_eps0.33_no_obstacle", "Fig. 5.8a (line reading): point mass, no obstacle, epsilon = 0.33",
      "pm", 2500.0, [], epsilon=0.33, start=on_axis, shape="line", note=why)
    s("fig5_8b_line_pm_eps0.33_one_obstacle", "Fig. 5.8b (line reading): point mass, one obstacle, epsilon = 0.33",
      "pm", 2500.0, one_axis, epsilon=0.33, start=on_axis, shape="line", note=why)
    s("fig5_12a_line_nh_eps0.1_no_obstacle", "Fig. 5.12a (line reading): unicycle, no obstacle, epsilon = 0.1",
      "nh", 2500.0, [], epsilon=0.1, start=on_axis, shape="line", note=why)
    s("fig5_12b_line_nh_eps0.1_two_obstacles", "Fig. 5.12b (line reading): unicycle, two obstacles on the axis, epsilon = 0.1",
      "nh", 2500.0, ON_AXIS, epsilon=0.1, start=on_axis, shape="line", note=why)
    s("fig5_13_line_nh_eps0.36_two_obstacles", "Fig. 5.13 (line reading): unicycle, two obstacles, epsilon = 0.36 (its limit here)",
      "nh", 2500.0, ON_AXIS, epsilon=0.36, start=on_axis, shape="line", note=why)
    s("fig5_13_line_fast_nh_eps1.05_two_obstacles", "Fig. 5.13 (line reading, fast-descent unicycle c_g = 2.4): two obstacles, epsilon = 1.05",
      "nh", 2500.0, ON_AXIS, epsilon=1.05, start=on_axis, shape="line", c_g=2.4,
      note=why + " Descent gain c_g = 2.4 (three times docs/model.md's 0.8), the gain at which this reading gives the thesis's limit.")
    s("fig5_19b_line_des_eps86.1_one_obstacle", "Fig. 5.19b (line reading): DES, one obstacle, epsilon = 86.1 (the thesis's limit)",
      "des", 120.0, one_axis, epsilon=86.1, start=on_axis, shape="line", note=why)
    # Unicycle, section 5.2.2.
    s("fig5_9_nh_no_obstacle", "Fig. 5.9: unicycle, no obstacle", "nh", 1500.0, [])
    s("fig5_10_nh_two_obstacles", "Fig. 5.10: unicycle, two obstacles", "nh", 2500.0, TWO)
    s("fig5_11_nh_four_obstacles", "Fig. 5.11: unicycle, four obstacles in the path", "nh", 2500.0, OBSTACLE_SETS[4],
      note="Four obstacles on the straight path (positions chosen; the thesis gives none).")
    s("fig5_12a_nh_eps0.1_no_obstacle", "Fig. 5.12a: unicycle, no obstacle, epsilon = 0.1", "nh", 2500.0, [], epsilon=0.1)
    s("fig5_12b_nh_eps0.1_two_obstacles", "Fig. 5.12b: unicycle, two obstacles, epsilon = 0.1", "nh", 2500.0, TWO, epsilon=0.1)
    s("fig5_13_nh_eps1.05_two_obstacles", "Fig. 5.13: unicycle, two obstacles, epsilon = 1.05", "nh", 2500.0, TWO, epsilon=1.05)
    # DES, section 5.2.3.
    fast = ("gamma = 500: the weights converge 8 times faster than the vehicle moves, the time-scale "
            "separation of the thesis's (4.16); with Table A.1's 20 the vehicle follows a half-learned "
            "model and overshoots (docs/reproduction.md, \"The DES path\").")
    s("fig5_14_des_quadratic_no_obstacle", "Fig. 5.14 and 5.15a: DES, quadratic basis, no obstacle", "des", 60.0, [],
      gamma=500.0, note=fast)
    s("fig5_15b_des_quadratic_two_obstacles", "Fig. 5.15b: DES, quadratic basis, two obstacles", "des", 120.0, TWO,
      gamma=500.0, note=fast)
    s("fig5_14_gamma20_des_quadratic_no_obstacle", "Fig. 5.14 with Table A.1's gamma = 20: DES, no obstacle", "des", 60.0, [],
      note="Table A.1's estimator gain, as printed: the path overshoots the source while the model is learned.")
    s("fig5_15b_gamma20_des_quadratic_two_obstacles", "Fig. 5.15b with Table A.1's gamma = 20: DES, two obstacles", "des",
      120.0, TWO, note="Table A.1's estimator gain, as printed: the path overshoots the source while the model is learned.")
    s("fig5_17a_des_order4", "Fig. 5.17a: DES, 4th-order basis", "des", 200.0, [], order=4)
    s("fig5_17b_des_order6", "Fig. 5.17b: DES, 6th-order basis", "des", 200.0, [], order=6)
    s("fig5_18_des_order8", "Fig. 5.18: DES, 8th-order basis", "des", 200.0, [], order=8)
    s("fig5_19a_des_no_perturbation", "Fig. 5.19: DES, two obstacles, without the adversarial signal", "des", 120.0, TWO)
    s("fig5_19b_des_eps20", "Fig. 5.19: DES, two obstacles, with the adversarial signal epsilon = 20", "des", 120.0, TWO, epsilon=20.0)
    # The trajectory-shape comparison (5.20, 5.21): the three controllers on one geometry.
    for law, t in [("pm", 2500.0), ("nh", 2500.0), ("des", 120.0)]:
        s(f"fig5_20_{law}_two_obstacles", f"Fig. 5.20 and 5.21: trajectory shapes, {law}, two obstacles", law, t, TWO)
    # Appendix A: 0 to more than six obstacles, point mass with epsilon = 0.01.
    for n, obs in OBSTACLE_SETS.items():
        note = "Obstacles on the straight path (positions chosen; the thesis gives none)." if n else ""
        s(f"figA1_pm_{n}_obstacles", f"Fig. A.1: point mass, {n} obstacles, epsilon = 0.01", "pm", 2500.0, obs, epsilon=0.01, note=note)
        s(f"figA2_nh_{n}_obstacles", f"Fig. A.2: unicycle, {n} obstacles", "nh", 2500.0, obs, note=note)
        s(f"figA3_des_{n}_obstacles", f"Fig. A.3: DES quadratic, {n} obstacles", "des", 120.0, obs, note=note)


if __name__ == "__main__":
    main()
