# hsim tasks. `just --list` shows them.

# Build the hsim binary (release).
build:
    cargo build --release

# Run the test suite (release mode: some tests run 10^7 integrator steps).
test:
    cargo test --workspace --release

# Run a scenario (default: the two-obstacle point mass) and write its log to out/.
run scenario="scenarios/pm_two_obstacles.toml":
    cargo run --release -p hsim-cli -- run {{scenario}}

# Check logs with the official Python MCAP reader and its protobuf decoder
# (pip install mcap mcap-protobuf-support foxglove-schemas-protobuf).
check-logs +files="out/*.mcap":
    python3 scripts/checks/check_logs.py {{files}}

# Watch a scenario live in Foxglove (Open connection: ws://localhost:8765).
live scenario="scenarios/pm_two_obstacles.toml":
    cargo run --release -p hsim-cli -- run --live {{scenario}}

# Regenerate the JSON Schemas of the file formats shipped in docs/schemas/.
schemas:
    cargo run --release -q -p hsim-cli -- schema scenario > docs/schemas/scenario.schema.json
    cargo run --release -q -p hsim-cli -- schema sweep > docs/schemas/sweep.schema.json

# The studies of the thesis's open questions: every table and figure of docs/open-questions.md.
open-questions:
    cargo build --release -p hsim-cli
    python3 scripts/studies/des_momentum.py
    python3 scripts/studies/moving_obstacles.py
    python3 scripts/studies/robot_limits.py
    python3 scripts/studies/stochastic.py
    cargo run --release -p controllers --example space_limits
    ./target/release/hsim run scenarios/pm3_two_spheres.toml scenarios/nh3_two_spheres.toml scenarios/des3_two_spheres.toml scenarios/pm3_moving_sphere.toml scenarios/smooth_vs_hybrid_3d_smooth.toml scenarios/smooth_vs_hybrid_3d_hybrid.toml --out out/space
    ./target/release/hsim plot out/space/pm3_two_spheres.mcap -o docs/figures/space_two_spheres.svg
    ./target/release/hsim plot out/space/nh3_two_spheres.mcap -o docs/figures/space_unicycle.svg
    ./target/release/hsim plot out/space/des3_two_spheres.mcap -o docs/figures/space_des.svg
    ./target/release/hsim plot out/space/pm3_moving_sphere.mcap -o docs/figures/space_moving_sphere.svg
    ./target/release/hsim plot out/space/smooth_vs_hybrid_3d_smooth.mcap out/space/smooth_vs_hybrid_3d_hybrid.mcap -o docs/figures/space_smooth_vs_hybrid.svg --title "smooth and hybrid law in space, tube signal at epsilon = 0.1"
    ./target/release/hsim sweep sweeps/space_limit.toml --out out/space-limit

# The studies in the signal fields (plume, two peaks, moving source, grid): docs/fields.md.
fields:
    cargo build --release -p hsim-cli
    python3 scripts/studies/fields.py

# Formatting and lints, as CI runs them.
lint:
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets --release -- -D warnings

# Everything CI runs.
ci:
    bash .ci/run

# Speed and memory figures (docs/performance.md).
bench:
    cargo run --release -p hsim-cli -- bench
