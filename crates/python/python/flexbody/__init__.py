"""flexbody: reduced flexible bodies and flexible multibody simulation, from Python.

A thin layer over the Rust crates of flexbody (every number comes from them):

- ``reduce(mesh_or_matrices, output, **options)`` — the ``reduce`` command in-process; returns
  the written ``Body``.
- ``Body.open(path)`` — a body file's datasets as read-only NumPy arrays.
- ``Scene.from_toml(path)`` / ``Scene.from_dict(d)`` — a validated scene.
- ``Simulation(scene)`` — step or run a scene, read its outputs, set loads between steps.

Errors are ``flexbody.Error`` subclasses carrying the command-line tools' messages.
Documentation: docs/python.md of the flexbody repository.
"""

from ._flexbody import (
    Body,
    BodyFileError,
    Error,
    InputError,
    ReduceError,
    Scene,
    SceneError,
    Simulation,
    SimulationError,
    Snapshot,
    StateError,
    __version__,
    reduce,
)

__all__ = [
    "Body",
    "BodyFileError",
    "Error",
    "InputError",
    "ReduceError",
    "Scene",
    "SceneError",
    "Simulation",
    "SimulationError",
    "Snapshot",
    "StateError",
    "__version__",
    "reduce",
]
