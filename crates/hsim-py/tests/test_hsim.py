"""The Python package against the CLI and the official MCAP reader (docs/python.md).

Runs use short horizons; the `hsim` binary is HSIM_BIN, else `hsim` on the PATH, else the
workspace's target/release/hsim.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import hsim

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = ROOT / "scenarios"
SWEEPS = ROOT / "sweeps"


def hsim_bin() -> str:
    found = os.environ.get("HSIM_BIN") or shutil.which("hsim")
    return found or str(ROOT / "target" / "release" / "hsim")


def cli(*args: str) -> str:
    """The CLI's standard output; fails the test on a non-zero exit."""
    done = subprocess.run([hsim_bin(), *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def cli_outcome(path: Path) -> dict:
    out = cli("run", str(path), "--no-log", "--threads", "1", "--json")
    return json.loads(out.splitlines()[0])["outcome"]


@pytest.fixture
def short(tmp_path: Path) -> Path:
    """The two-obstacle scenario cut to 30 s, starting just before the first obstacle."""
    text = (SCENARIOS / "pm_two_obstacles.toml").read_text()
    text = text.replace('name = "pm_two_obstacles"', 'name = "short"')
    text = text.replace("t_final = 2500.0", "t_final = 30.0")
    text = text.replace("start = [-0.5, 0.5]", "start = [-0.3, 0.46]")
    text = text.replace("k = 0.002 ", "k = 0.02  ")
    path = tmp_path / "short.toml"
    path.write_text(text)
    return path


def test_the_shipped_scenario_gives_the_clis_outcome_and_its_trajectory():
    path = SCENARIOS / "pm_two_obstacles.toml"
    r = hsim.run(hsim.load_scenario(str(path)), trajectory=True)
    assert r.outcome == cli_outcome(path)
    assert r.outcome["status"] == "converged"
    t = r.trajectory
    assert t is not None and len(t.t) == len(t.x) == len(t.J) > 1000
    assert t.t[-1] == r.outcome["t_end"]
    assert len(t.jumps["kind"]) == r.outcome["jumps"]["d1a"] + r.outcome["jumps"]["d1b"] + (
        r.outcome["jumps"]["d2"] + r.outcome["jumps"]["d3"]
    )


def test_a_log_from_python_is_byte_identical_to_the_clis(short: Path, tmp_path: Path):
    r = hsim.run(str(short), log=tmp_path / "py")
    cli("run", str(short), "--out", str(tmp_path / "cli"))
    mine = (tmp_path / "py" / "short.mcap").read_bytes()
    theirs = (tmp_path / "cli" / "short.mcap").read_bytes()
    assert r.log == tmp_path / "py" / "short.mcap"
    assert mine == theirs
    assert r.outcome == cli_outcome(short)


def official_states(path: Path):
    """/state and /events of a log as the official mcap package decodes them."""
    states, jumps = [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, proto in reader.iter_decoded_messages(
            topics=["/state", "/events"]
        ):
            if channel.topic == "/state":
                states.append(proto)
            else:
                jumps.append((message.log_time * 1e-9, proto.name))
    return states, jumps


def test_the_arrays_are_the_log_as_the_official_reader_reads_it(short: Path, tmp_path: Path):
    r = hsim.run(str(short), log=tmp_path, trajectory=True)
    states, jumps = official_states(tmp_path / "short.mcap")
    back = hsim.read_log(tmp_path / "short.mcap")
    assert back.outcome["status"] == r.outcome["status"]
    for t in (r.trajectory, back.trajectory):
        assert len(t.t) == len(states) > 100
        for ours, theirs in [("t", "t"), ("j", "j"), ("x", "x"), ("y", "y"), ("q", "q"),
                             ("p", "p"), ("c", "c"), ("J", "J"), ("distance", "distance")]:
            want = np.array([getattr(s, theirs) for s in states])
            assert np.array_equal(t.states[ours], want), ours
        assert t.law, "the law's own states"
        for name, col in t.law.items():
            assert np.array_equal(col, np.array([getattr(s, name) for s in states])), name
        assert list(zip(t.jumps["t"], t.jumps["kind"])) == jumps
        assert len(jumps) > 0


def test_a_run_in_space_gives_its_height_as_the_official_reader_reads_it(tmp_path: Path):
    s = hsim.load_scenario(str(SCENARIOS / "pm3_two_spheres.toml")).set("t_final", 20.0)
    r = hsim.run(s, log=tmp_path, trajectory=True)
    states, _ = official_states(tmp_path / "pm3_two_spheres.mcap")
    t = r.trajectory
    assert len(t.t) == len(states) > 100
    assert t.z[0] == 0.5 and np.array_equal(t.z, np.array([s.z for s in states]))
    assert sorted(t.law) == ["xi_x", "xi_y", "xi_z"]


def test_the_unicycle_in_space_gives_its_pitch_as_the_official_reader_reads_it(tmp_path: Path):
    s = hsim.load_scenario(str(SCENARIOS / "nh3_two_spheres.toml")).set("t_final", 5.0)
    r = hsim.run(s, log=tmp_path, trajectory=True)
    states, _ = official_states(tmp_path / "nh3_two_spheres.mcap")
    t = r.trajectory
    assert len(t.t) == len(states) > 100
    assert sorted(t.law) == ["nu", "pitch"]
    assert np.array_equal(t.law["pitch"], np.array([s.pitch for s in states]))
    assert np.array_equal(t.heading, np.array([s.heading for s in states]))
    # The pitch starts level and turns (its dither at 2w/3 is faster than the samples).
    assert t.law["pitch"][0] == 0.0 and np.ptp(t.law["pitch"]) > 0.05


def test_errors_keep_the_file_line_and_key(tmp_path: Path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\nt_final = 10.0\n\n[sensor]\neta = 1.5\n')
    with pytest.raises(hsim.ScenarioError) as e:
        hsim.load_scenario(str(bad))
    assert (e.value.file, e.value.line, e.value.key) == (str(bad), 5, "sensor.eta")
    assert "bad.toml:5" in str(e.value)
    with pytest.raises(ValueError) as e:
        hsim.Scenario.from_toml('t_final = 10.0\n[vehicle]\nspeed_of_light = 3\n', "x.toml")
    assert e.value.line == 3 and e.value.key == "vehicle.speed_of_light"


def test_a_dotted_key_is_set_as_a_sweep_sets_it(short: Path):
    s = hsim.load_scenario(str(short))
    eps = s.set("perturbation.epsilon", 0.1)
    assert json.loads(eps.resolved_json())["perturbation"]["epsilon"] == 0.1
    assert json.loads(s.resolved_json())["perturbation"]["epsilon"] == 0.0
    moved = s.set("obstacles[1].center", [1.5, 0.2])
    assert json.loads(moved.resolved_json())["obstacles"][1]["center"] == [1.5, 0.2]
    with pytest.raises(hsim.ScenarioError) as e:
        s.set("sensor.eta", 1.5)
    assert e.value.key == "sensor.eta"


def test_a_sweeps_rows_are_the_clis_summary(tmp_path: Path):
    got = hsim.sweep(SWEEPS / "ci_grid.toml", threads=2)
    cli("sweep", str(SWEEPS / "ci_grid.toml"), "--out", str(tmp_path), "--threads", "2")
    want = pd.read_csv(tmp_path / "summary.csv")
    assert len(got.rows) == 8
    pd.testing.assert_frame_equal(
        got.rows.drop(columns="wall_seconds"), want.drop(columns="wall_seconds")
    )
    assert got.limits is None and "8 runs in the summary" in got.report


def test_a_grid_given_as_a_dict_is_the_sweep_file(tmp_path: Path):
    import tomllib

    grid = tomllib.loads((SWEEPS / "ci_grid.toml").read_text())
    grid["base"] = str(SWEEPS / grid["base"])
    got = hsim.sweep(grid, threads=2)
    want = hsim.sweep(SWEEPS / "ci_grid.toml", threads=2)
    assert len(got.rows) == 8
    pd.testing.assert_frame_equal(
        got.rows.drop(columns="wall_seconds"), want.rows.drop(columns="wall_seconds")
    )
    bad = dict(grid, axis=[{"key": "perturbation.epsilon", "values": [-1.0]}])
    with pytest.raises(hsim.ScenarioError) as e:
        hsim.sweep(bad)
    assert "epsilon" in str(e.value)


def test_a_limit_search_gives_its_limits(tmp_path: Path):
    got = hsim.sweep(SWEEPS / "ci_limit.toml", out=tmp_path / "py")
    cli("sweep", str(SWEEPS / "ci_limit.toml"), "--out", str(tmp_path / "cli"))
    want = pd.read_csv(tmp_path / "cli" / "limits.csv")
    pd.testing.assert_frame_equal(got.limits, want)


LONG_SWEEP = """
name = "long"
base = "{base}"
[set]
t_final = 2500.0
[[axis]]
key = "perturbation.epsilon"
values = [{values}]
"""


def test_ctrl_c_stops_a_sweep_with_keyboard_interrupt_and_no_partial_summary(tmp_path: Path):
    values = ", ".join(f"{0.001 * k}" for k in range(400))
    sweep = tmp_path / "long.toml"
    base = (SCENARIOS / "pm_two_obstacles.toml").as_posix()
    sweep.write_text(LONG_SWEEP.format(base=base, values=values))
    out = tmp_path / "out"
    code = textwrap.dedent(
        f"""
        import sys, hsim
        print("started", flush=True)
        try:
            hsim.sweep({str(sweep)!r}, out={str(out)!r}, threads=2)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(130)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    # Until the sweep has written its empty summary: it is running.
    while not (out / "summary.csv").exists():
        assert p.poll() is None
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    rest, _ = p.communicate(timeout=120)
    assert p.returncode == 130 and rest.strip() == "interrupted"
    rows = pd.read_csv(out / "summary.csv")
    assert len(rows) == 0, "no partial summary"
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))


def test_the_gil_is_released_while_a_run_runs(short: Path):
    long = hsim.load_scenario(str(SCENARIOS / "pm_two_obstacles.toml"))
    short_sc = hsim.load_scenario(str(short))
    results = {}
    t = threading.Thread(target=lambda: results.update(long=hsim.run(long)))
    t.start()
    # Whole short runs while the long one runs: more than one only if the long run has let go
    # of the GIL (holding it, it would keep this thread waiting until its end).
    done = 0
    while t.is_alive():
        hsim.run(short_sc)
        done += 1
    t.join()
    assert done > 2, done
    assert results["long"].outcome == hsim.run(long).outcome
