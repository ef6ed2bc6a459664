"""Type stubs of the flexbody package (the native module flexbody._flexbody)."""

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
FloatArray = npt.NDArray[np.float64]

class Error(Exception): ...
class SceneError(Error): ...
class BodyFileError(Error): ...
class ReduceError(Error): ...
class SimulationError(Error): ...
class InputError(Error): ...
class StateError(Error): ...

class Body:
    """A body file's datasets as read-only NumPy arrays (SI units, interleaved DOFs)."""

    path: "os.PathLike[str]"  # pathlib.Path
    summary: Optional[str]
    created_by: str
    uses: List[str]
    source_sha256: str
    source_name: str
    nodes: FloatArray  # (n, 3) m
    node_tags: npt.NDArray[np.int64]  # (n,)
    surface: npt.NDArray[np.uint32]  # (t, 3)
    elements: Dict[str, npt.NDArray[np.uint32]]  # kind -> (e, k)
    node_sets: Dict[str, npt.NDArray[np.uint32]]
    materials: Dict[str, Dict[str, float]]  # region -> {"E", "nu", "rho"}
    interfaces: Dict[str, Dict[str, Any]]
    modes: Optional[FloatArray]  # (3n, m) 1/sqrt(kg)
    eigenvalues: Optional[FloatArray]  # (m,) 1/s^2
    frequencies: Optional[FloatArray]  # (m,) Hz
    residuals: Optional[FloatArray]  # (m,)
    basis_kind: Optional[str]
    mode_labels: Optional[List[str]]
    reduced: Optional[Dict[str, Optional[FloatArray]]]
    invariants: Optional[Dict[str, Any]]
    invariants_lumped: Optional[Dict[str, Any]]
    fe: Optional[Dict[str, Any]]
    n_nodes: int
    n_modes: int
    @staticmethod
    def open(path: PathLike) -> "Body": ...

Matrices = Union[
    Tuple[Any, Any, npt.ArrayLike],
    Tuple[Any, Any, npt.ArrayLike, Mapping[str, Any]],
    Mapping[str, Any],
]

def reduce(source: Union[PathLike, Matrices, None], output: PathLike, **options: Any) -> Body:
    """The `reduce` command in-process; options are its long options with `_` for `-`."""

class Scene:
    path: "os.PathLike[str]"  # pathlib.Path
    toml: str
    end_time: float
    bodies: List[str]
    joints: List[str]
    forces: List[str]
    outputs: List[str]
    @staticmethod
    def from_toml(path: PathLike) -> "Scene": ...
    @staticmethod
    def from_dict(d: Mapping[str, Any], base_dir: Optional[PathLike] = None) -> "Scene": ...

class Snapshot:
    time: float

class Simulation:
    time: float
    step_size: float
    end_time: float
    steps_taken: int
    output_names: List[str]
    times: FloatArray
    inputs: List[str]
    failure: Optional[str]
    def __init__(self, scene: Scene) -> None: ...
    def step(self) -> None: ...
    def run(
        self, until: Optional[float] = None, progress: Optional[Callable[[float], Any]] = None
    ) -> None: ...
    def output(self, name: str) -> FloatArray: ...
    def latest(self, name: str) -> FloatArray: ...
    def columns(self, name: str) -> List[str]: ...
    def unit(self, name: str) -> str: ...
    def outputs(self) -> Dict[str, FloatArray]: ...
    def state(self) -> Dict[str, Any]: ...
    def set_state(self, q: FloatArray, v: FloatArray) -> None: ...
    def save(self) -> Snapshot: ...
    def restore(self, snapshot: Snapshot) -> None: ...
    def set_input(self, name: str, value: float) -> None: ...
    def input(self, name: str) -> float: ...
    def set_load(
        self, load: str, force: Optional[Sequence[float]] = None,
        torque: Optional[Sequence[float]] = None,
    ) -> None: ...
    def stats(self) -> Dict[str, float]: ...
    def write_results(self, path: PathLike) -> None: ...
    def write_csv(self, dir: PathLike) -> None: ...
