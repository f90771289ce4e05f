"""hsim from Python: scenarios, runs, sweeps and logs of the hybrid extremum-seeking simulator.

A thin layer over the Rust library the ``hsim`` command is built on (docs/python.md): the
loading, validation, dotted keys, runs, sweeps, logs and their reading back are the library's,
so a run from Python is the CLI's run of the same scenario, to the last bit.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Union

import numpy as np

from . import _hsim
from ._hsim import LogError, Scenario, ScenarioError, load_scenario

__version__ = _hsim.__version__
__all__ = [
    "Log",
    "LogError",
    "Run",
    "Scenario",
    "ScenarioError",
    "Sweep",
    "Trajectory",
    "load_scenario",
    "read_log",
    "run",
    "sweep",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclass
class Trajectory:
    """A run's /state samples and jumps as NumPy arrays, as its log holds them.

    ``states``: t, j, x, y, z (0 in the plane), heading, q, p, r, c, J, J_q, distance
    (docs/log-format.md);
    ``law``: the law's own states by name; ``jumps``: t, kind, message.
    """

    states: Dict[str, np.ndarray]
    law: Dict[str, np.ndarray]
    jumps: Dict[str, Any]

    def __getattr__(self, name: str) -> np.ndarray:
        states = self.__dict__.get("states", {})
        law = self.__dict__.get("law", {})
        if name in states:
            return states[name]
        if name in law:
            return law[name]
        raise AttributeError(name)

    def to_pandas(self) -> "Any":
        """The samples as a pandas DataFrame: the state columns, then the law's."""
        import pandas as pd

        return pd.DataFrame({**self.states, **self.law})


def _trajectory(d: Optional[Dict[str, Any]]) -> Optional[Trajectory]:
    return None if d is None else Trajectory(d["states"], d["law"], d["jumps"])


@dataclass
class Run:
    """One run: its outcome as ``hsim run --json`` prints it, its log, its trajectory."""

    name: str
    outcome: Dict[str, Any]
    log: Optional[Path]
    wall_seconds: float
    trajectory: Optional[Trajectory]


def _scenario(scenario: Union[Scenario, PathLike]) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(os.fspath(scenario))


def run(
    scenario: Union[Scenario, PathLike],
    log: Optional[PathLike] = None,
    rate: Optional[float] = None,
    trajectory: bool = False,
) -> Run:
    """Runs ``scenario`` (a Scenario or a file) as ``hsim run`` does.

    ``log``: a folder for its log ``<name>.mcap`` (None: no log); ``rate``: log samples per
    simulated second (the key ``log.rate``); ``trajectory``: also return the sampled
    trajectory as NumPy arrays. The GIL is released while it runs; Ctrl-C stops it and raises
    KeyboardInterrupt, with no log left behind.
    """
    sc = _scenario(scenario)
    if rate is not None:
        sc = sc.set("log.rate", float(rate))
    r = _hsim.run(sc, None if log is None else os.fspath(log), trajectory)
    return Run(
        name=r["name"],
        outcome=json.loads(r["outcome"]),
        log=None if r["log"] is None else Path(r["log"]),
        wall_seconds=r["wall_seconds"],
        trajectory=_trajectory(r["trajectory"]),
    )


@dataclass
class Sweep:
    """A sweep's rows as its summary.csv holds them, and the limits of a limit search."""

    rows: "Any"
    limits: "Optional[Any]"
    report: str


def _read_sweep(out: Path, report: str) -> Sweep:
    import pandas as pd

    limits = out / "limits.csv"
    return Sweep(
        rows=pd.read_csv(out / "summary.csv"),
        limits=pd.read_csv(limits) if limits.exists() else None,
        report=report,
    )


def sweep(
    path_or_grid: Union[PathLike, Mapping[str, Any]],
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    scalar: bool = False,
    resume: bool = False,
) -> Sweep:
    """Runs a sweep as ``hsim sweep`` does; its rows as a pandas DataFrame.

    ``path_or_grid``: a sweep file, or its table as a dict (the file's keys: ``base``,
    ``set``, ``axis``, ``limit``, ...; a relative ``base`` is taken from the working
    directory). ``out``: the output folder (None: a temporary one, removed after reading);
    ``threads``, ``scalar`` and ``resume`` as the CLI's flags. The progress bar shows on a
    terminal as the CLI's does. Ctrl-C stops it cleanly and raises KeyboardInterrupt: a
    temporary folder is removed, a given one keeps the completed runs for ``resume=True``, as
    the CLI does.
    """
    if isinstance(path_or_grid, Mapping):
        with tempfile.TemporaryDirectory(prefix="hsim-grid-") as tmp:
            return sweep(_grid_file(path_or_grid, Path(tmp)), out, threads, scalar, resume)
    path = os.fspath(path_or_grid)
    if out is not None:
        report = _hsim.sweep(path, os.fspath(out), threads, scalar, resume)
        return _read_sweep(Path(out), report)
    with tempfile.TemporaryDirectory(prefix="hsim-sweep-") as tmp:
        report = _hsim.sweep(path, tmp, threads, scalar, False)
        return _read_sweep(Path(tmp), report)


def _grid_file(grid: Mapping[str, Any], folder: Path) -> Path:
    """The grid ``grid`` written as a sweep file in ``folder``, its base made absolute."""
    table = dict(grid)
    if "base" in table:
        table["base"] = os.path.abspath(os.fspath(table["base"]))
    table.setdefault("name", "grid")
    path = folder / "sweep.toml"
    path.write_text(_hsim.toml_text(table), encoding="utf-8")
    return path


@dataclass
class Log:
    """An hsim log read back: its metadata, its scenario's text and its trajectory."""

    scenario: Dict[str, str]
    outcome: Dict[str, str]
    scenario_toml: str
    trajectory: Trajectory


def read_log(path: PathLike) -> Log:
    """Reads an hsim MCAP log with the library's own reader (every CRC checked)."""
    d = _hsim.read_log(os.fspath(path))
    t = d["trajectory"]
    traj = Trajectory(t["states"], t["law"], t["jumps"])
    return Log(d["scenario"], d["outcome"], d["scenario_toml"], traj)
