#!/usr/bin/env bash
# Regenerates the thesis reproduction from a clean clone: runs every study of scenarios/thesis/,
# draws its figures into docs/figures/, and writes the outcome table of docs/reproduction.md and
# the expectations of the regression test (scenarios/thesis/expectations.json) from that same run.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q -p hsim-cli
hsim=target/release/hsim
out=out/thesis
rm -rf "$out"
mkdir -p "$out" docs/figures
"$hsim" run scenarios/thesis/*.toml --out "$out" --json > "$out/outcomes.jsonl"

plot() { # plot FIGURE TITLE RUN...
  local fig=$1 title=$2
  shift 2
  local logs=()
  for r in "$@"; do logs+=("$out/$r.mcap"); done
  "$hsim" plot "${logs[@]}" -o "docs/figures/$fig.svg" --title "$title"
}
plot fig5_5a "Fig. 5.5a: point mass, no obstacle" fig5_5a_pm_no_obstacle
plot fig5_5b "Fig. 5.5b: point mass, one obstacle" fig5_5b_pm_one_obstacle
plot fig5_6 "Fig. 5.6: point mass, four obstacles" fig5_6_pm_multiple_obstacles
plot fig5_7 "Fig. 5.7: point mass, four obstacles, epsilon = 0.1" fig5_7_pm_eps0.1_multiple_obstacles
plot fig5_8 "Fig. 5.8: point mass, epsilon = 0.33, without and with one obstacle" fig5_8a_pm_eps0.33_no_obstacle fig5_8b_pm_eps0.33_one_obstacle
plot fig5_7_line "Fig. 5.7, line-holding reading: point mass, two obstacles on the axis, epsilon = 0.1" fig5_7_line_pm_eps0.1_two_obstacles
plot fig5_8_line "Fig. 5.8, line-holding reading: point mass, epsilon = 0.33, without and with one obstacle" fig5_8a_line_pm_eps0.33_no_obstacle fig5_8b_line_pm_eps0.33_one_obstacle
plot fig5_9 "Fig. 5.9: unicycle, no obstacle" fig5_9_nh_no_obstacle
plot fig5_10 "Fig. 5.10: unicycle, two obstacles" fig5_10_nh_two_obstacles
plot fig5_11 "Fig. 5.11: unicycle, four obstacles" fig5_11_nh_four_obstacles
plot fig5_12 "Fig. 5.12: unicycle, epsilon = 0.1, without and with two obstacles" fig5_12a_nh_eps0.1_no_obstacle fig5_12b_nh_eps0.1_two_obstacles
plot fig5_13 "Fig. 5.13: unicycle, two obstacles, epsilon = 1.05" fig5_13_nh_eps1.05_two_obstacles
plot fig5_12_line "Fig. 5.12, line-holding reading: unicycle, epsilon = 0.1, without and with two obstacles" fig5_12a_line_nh_eps0.1_no_obstacle fig5_12b_line_nh_eps0.1_two_obstacles
plot fig5_13_line "Fig. 5.13, line-holding reading: unicycle, epsilon = 0.36 (c_g = 0.8) and 1.05 (c_g = 2.4)" fig5_13_line_nh_eps0.36_two_obstacles fig5_13_line_fast_nh_eps1.05_two_obstacles
plot fig5_14_15a "Fig. 5.14, 5.15a: DES quadratic, no obstacle" fig5_14_des_quadratic_no_obstacle
plot fig5_15b "Fig. 5.15b: DES quadratic, two obstacles" fig5_15b_des_quadratic_two_obstacles
plot fig5_15b_gamma20 "Fig. 5.14, 5.15b with Table A.1's gamma = 20: DES quadratic, without and with two obstacles" fig5_14_gamma20_des_quadratic_no_obstacle fig5_15b_gamma20_des_quadratic_two_obstacles
plot fig5_17_18 "Fig. 5.17, 5.18: DES of order 4, 6 and 8" fig5_17a_des_order4 fig5_17b_des_order6 fig5_18_des_order8
plot fig5_19 "Fig. 5.19: DES, two obstacles, without and with epsilon = 20" fig5_19a_des_no_perturbation fig5_19b_des_eps20
plot fig5_19_line "Fig. 5.19b, line-holding reading: DES, one obstacle, epsilon = 86.1" fig5_19b_line_des_eps86.1_one_obstacle
plot fig5_20_21 "Fig. 5.20, 5.21: point mass, unicycle and DES, two obstacles" fig5_20_pm_two_obstacles fig5_20_nh_two_obstacles fig5_20_des_two_obstacles
for law in pm nh des; do
  case $law in pm) fig=A1; what="point mass, epsilon = 0.01";; nh) fig=A2; what="unicycle";; des) fig=A3; what="DES quadratic";; esac
  for n in 0 1 2 3 4 7; do
    plot "fig${fig}_$n" "Fig. $fig: $what, $n obstacles" "fig${fig}_${law}_${n}_obstacles"
  done
done

# The obstruction pictured in README.md: the smooth law held, the hybrid law passing.
"$hsim" run scenarios/smooth_vs_hybrid_line_smooth.toml scenarios/smooth_vs_hybrid_line_hybrid.toml --out "$out" > /dev/null
"$hsim" plot "$out/smooth_vs_hybrid_line_smooth.mcap" "$out/smooth_vs_hybrid_line_hybrid.mcap" --wedges \
  -o docs/smooth_vs_hybrid_line.svg --title "Line-holding signal, epsilon = 0.1: smooth law held, hybrid law passing"

python3 scripts/reproduction/reproduction_table.py "$out/outcomes.jsonl" scenarios/thesis/expectations.json docs/reproduction.md
echo "reproduction regenerated: docs/reproduction.md, docs/figures/, scenarios/thesis/expectations.json"
