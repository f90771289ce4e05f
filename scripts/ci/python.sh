#!/usr/bin/env bash
# CI: the Python package (crates/hsim-py, docs/python.md). Installs it into a fresh virtual
# environment by README.md's command (pip builds the wheel with maturin), with the test
# dependencies, and runs the pytest suite against the CLI (target/release/hsim, built first)
# and the official MCAP reader; then the example of docs/python.md on a coarse grid.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q -p hsim-cli
export HSIM_BIN="$PWD/target/release/hsim"

work=out/python
rm -rf "$work" && mkdir -p "$work"
# Debian's python3 makes virtual environments only with its venv package.
if ! python3 -c "import ensurepip" 2>/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
fi
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
# README.md's install command, in the fresh environment: pip builds the wheel with maturin, the
# build backend of crates/hsim-py/pyproject.toml, and installs it.
"$py" -m pip install --quiet --disable-pip-version-check ./crates/hsim-py
"$py" -m pip install --quiet --disable-pip-version-check \
  "pytest>=7,<10" "numpy>=1.21,<3" "pandas>=1.5,<4" "matplotlib>=3.5,<4" \
  "mcap>=1.2,<2" "mcap-protobuf-support>=0.5,<1"
"$py" -c "import hsim; print('hsim', hsim.__version__, 'from', hsim.__file__)"
"$py" -m pytest -q crates/hsim-py/tests

echo "== the example of docs/python.md, on a coarse grid"
HSIM_EXAMPLE_COARSE=1 "$py" examples/python_limits.py
test -s out/python_limits.png
