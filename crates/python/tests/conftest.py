"""Shared fixtures of the flexbody Python tests.

The package is imported at collection: a missing or broken wheel fails the whole suite (it is
never skipped). The command-line binaries (`reduce`, `simulate`) come from FLEXBODY_BIN_DIR
(set by `make test-python`), else target/release; the tests that compare with them fail when
they are missing.
"""

import os
import pathlib
import subprocess

import pytest

import flexbody  # noqa: F401  (a missing wheel fails here, for every test)

ROOT = pathlib.Path(__file__).resolve().parents[3]
MESHES = ROOT / "data" / "meshes"
SCENES = ROOT / "data" / "scenes"

if (ROOT / "crates" / "python" / "python") in pathlib.Path(flexbody.__file__).resolve().parents:
    raise ImportError(
        f"flexbody was imported from the source tree ({flexbody.__file__}), not the installed "
        "wheel: run `make python` and run pytest from the repository root"
    )


def binary(name: str) -> pathlib.Path:
    """Path of a flexbody command-line binary; fails the test if it is not built."""
    d = pathlib.Path(os.environ.get("FLEXBODY_BIN_DIR", ROOT / "target" / "release"))
    p = d / name
    if not p.is_file():
        pytest.fail(f"{p} is missing: build it with `cargo build --release --bins` (make build)")
    return p


def run_cli(name: str, *args, check=True) -> subprocess.CompletedProcess:
    """Runs a flexbody binary with `args`; returns the finished process."""
    proc = subprocess.run(
        [str(binary(name)), *map(str, args)], capture_output=True, text=True, cwd=ROOT
    )
    if check and proc.returncode != 0:
        pytest.fail(f"{name} {' '.join(map(str, args))} failed:\n{proc.stderr}")
    return proc


@pytest.fixture(scope="session")
def hex8_body(tmp_path_factory):
    """A Craig–Bampton body of the bundled hex8 block (left, right:rbe3; 6 modes) with every
    group a body file can have: modes, reduced matrices, FFRF and lumped invariants, /fe."""
    out = tmp_path_factory.mktemp("hex8") / "block.h5"
    return flexbody.reduce(
        MESHES / "block_hex8.msh",
        out,
        basis="cb",
        interface=["left", "right:rbe3"],
        modes=6,
        for_="ffrf,ffrf-lumped,ffrf-full",
    )


@pytest.fixture(scope="session")
def pendulum_body(tmp_path_factory):
    """The body of the bundled pendulum scene, made as `make demo` makes out/pendulum.h5
    (Craig–Bampton on 'left', 32 modes; only what the ffrf scene reads)."""
    out = tmp_path_factory.mktemp("pendulum") / "pendulum.h5"
    return flexbody.reduce(
        MESHES / "block_tet10.msh", out, basis="cb", interface="left", modes=32
    )
