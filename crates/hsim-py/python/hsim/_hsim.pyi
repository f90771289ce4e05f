"""Type stubs of the extension module hsim._hsim (the Rust half of the package)."""

from typing import Any, Dict, Optional, Sequence, Union

__version__: str

Value = Union[bool, int, float, str, Sequence["Value"]]

class ScenarioError(ValueError):
    """A scenario or sweep that cannot be read or is invalid."""

    file: str
    line: int
    key: str

class LogError(ValueError):
    """A file that is not an hsim log, or a damaged one."""

class Scenario:
    """A validated scenario, ready to run."""

    @staticmethod
    def from_toml(text: str, path: str = "scenario.toml") -> "Scenario": ...
    def set(self, key: str, value: Value) -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def t_final(self) -> float: ...
    def resolved_json(self) -> str: ...
    def to_toml(self) -> str: ...

def load_scenario(path: str) -> Scenario: ...
def run(scenario: Scenario, log: Optional[str] = None, trajectory: bool = False) -> Dict[str, Any]: ...
def sweep(
    path: str,
    out: str,
    threads: Optional[int] = None,
    scalar: bool = False,
    resume: bool = False,
) -> str: ...
def read_log(path: str) -> Dict[str, Any]: ...
def toml_text(table: Dict[str, Any]) -> str: ...
