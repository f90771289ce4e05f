#!/usr/bin/env bash
# A full disk, for real: a small tmpfs filled up while hsim writes to it. hsim sweep and
# hsim run must fail with exit code 2 and the operating system's words, leave no partial log,
# keep the summary whole up to its last complete row, and --resume must finish the sweep once
# space is free again. Needs root (mount); CI runs as root.
set -euo pipefail
cd "$(dirname "$0")/../.."
hsim=./target/release/hsim
mnt=$(mktemp -d)
mount -t tmpfs -o size=64k tmpfs "$mnt"
trap 'umount "$mnt"; rmdir "$mnt"' EXIT

fail() { echo "full disk: $*" >&2; exit 1; }

# Leave about 2 KiB: the sweep's summary fills it after a few rows.
head -c $((57 * 1024)) /dev/zero > "$mnt/filler" || true
set +e
$hsim sweep sweeps/ci_grid.toml --out "$mnt/sweep" 2> /tmp/hsim-full-sweep.txt
rc=$?
set -e
err=$(cat /tmp/hsim-full-sweep.txt)
[ "$rc" = 2 ] || fail "sweep exit code $rc, want 2 ($err)"
grep -q "No space left on device" <<< "$err" || fail "sweep message: $err"
python3 - "$mnt/sweep/summary.jsonl" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().split("\n")
complete = [l for l in lines[:-1]]
for l in complete:
    json.loads(l)
print(f"full disk: {len(complete)} complete rows kept")
PY

# hsim run on the same full disk: exit 2, the OS's words, no file left behind.
set +e
$hsim run scenarios/pm_two_obstacles.toml --out "$mnt/run" 2> /tmp/hsim-full-run.txt
rc=$?
set -e
[ "$rc" = 2 ] || fail "run exit code $rc, want 2"
grep -q "No space left on device" /tmp/hsim-full-run.txt || fail "run message: $(cat /tmp/hsim-full-run.txt)"
[ -z "$(ls -A "$mnt/run")" ] || fail "run left $(ls -A "$mnt/run")"

# Space freed: --resume completes the sweep.
rm "$mnt/filler"
$hsim sweep sweeps/ci_grid.toml --out "$mnt/sweep" --resume > /dev/null
rows=$(($(wc -l < "$mnt/sweep/summary.csv") - 1))
[ "$rows" = 8 ] || fail "resumed summary has $rows rows, want 8"
echo "full disk: sweep and run fail with exit 2 and the OS's words; --resume completes (8 rows)"
