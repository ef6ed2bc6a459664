# flexbody — set-up, demo and tests. `make demo` and `make test` install what a fresh Debian machine lacks.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PY_PACKAGES := numpy scipy h5py meshio gmsh ngsolve exudyn fmpy
CARGO ?= cargo
BIN := $(or $(CARGO_TARGET_DIR),target)/release
export FLEXBODY_PYTHON := $(abspath $(PY))

.PHONY: all deps sysdeps pydeps build demo test test-long lint fmt bench bench-reduce bench-cb bench-pendulum bench-full bench-rotor reference meshes clean-out python test-python bench-python

all: build

## System packages (Debian): HDF5 C library and pkg-config for the hdf5-metno crate.
sysdeps:
	@if ! pkg-config --exists hdf5 2>/dev/null || ! command -v pkg-config >/dev/null; then \
	  echo "installing libhdf5-dev pkg-config (apt-get)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq libhdf5-dev pkg-config >/dev/null; \
	fi

## Optional engine of `reduce --engine slepc` (docs/slepc.md): PETSc, SLEPc, MUMPS, Open MPI
## (142 packages, 580 MB, 1 min 45 s measured the first time; nothing when installed). The product builds and
## runs without them (`make build` does not install them); `make test` does, so that the engine
## test runs (crates/reduce/tests/engine_slepc.rs, FLEXBODY_REQUIRE_SLEPC=1).
SLEPC_PACKAGES := petsc-dev slepc-dev libmumps-dev openmpi-bin
.PHONY: sysdeps-slepc
sysdeps-slepc:
	@if [ "$$(dpkg-query -W -f='$${Status}\n' $(SLEPC_PACKAGES) 2>/dev/null | grep -c 'ok installed')" != 4 ]; then \
	  echo "installing $(SLEPC_PACKAGES) (apt-get, about 2 minutes)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(SLEPC_PACKAGES) >/dev/null; \
	fi

## Python venv with the reference and peer tools (never used on the product's path).
pydeps: $(VENV)/.stamp
$(VENV)/.stamp:
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q --disable-pip-version-check $(PY_PACKAGES)
	touch $@

## fmpy (the FMU importer of crates/runtime/tests/fmu_export.rs) also into a venv made before
## it was in PY_PACKAGES.
.PHONY: pyfmpy
pyfmpy: pydeps
	@$(PY) -c "import fmpy" 2>/dev/null || $(VENV)/bin/pip install -q --disable-pip-version-check fmpy

deps: sysdeps pydeps pyfmpy

build: sysdeps
	$(CARGO) build --release --workspace --bins

## Reduce the bundled meshes to body files, simulate the bundled flexible pendulum, and run the
## studies of the pendulum and of the falling beam (positions, and stresses with and without
## static modes).
demo: deps build
	mkdir -p out
	$(BIN)/reduce data/meshes/block_tet10.msh -o out/block.h5 --modes 12 --material steel
	$(BIN)/reduce data/meshes/block_tet10.msh -o out/block_clamped.h5 --modes 10 --fix left
	$(BIN)/reduce data/meshes/block_tet10.msh -o out/block_cb.h5 --basis cb --interface left --interface right:rbe3 --modes 8 --stress-modes
	$(PY) -c "import h5py; f=h5py.File('out/block.h5'); print('out/block.h5:', dict(f.attrs)['format'], 'modes', f['modes/basis'].shape)"
	$(BIN)/reduce data/meshes/block_tet10.msh -o out/pendulum.h5 --basis cb --interface left --modes 32 --for ffrf,ffrf-full
	$(BIN)/simulate data/scenes/pendulum.toml -o out/pendulum.results.h5 --csv out/pendulum-csv --vtu out/pendulum-vtu --vtu-every 10 --plot
	mkdir -p out/pendulum-study
	$(BIN)/simulate data/scenes/pendulum.toml --study -o out/pendulum-study/pendulum.results.h5
	@echo "study of the pendulum ([study] of data/scenes/pendulum.toml): out/pendulum-study/study.csv, out/pendulum-study/study.svg"
	$(BIN)/reduce data/meshes/beam_tet10.msh -o out/beam.h5 --modes 32 --interface left:rbe3 --interface right:rbe3 -E 2e8 --nu 0.3 --rho 1000 --for ffrf,ffrf-lumped,ffrf-full,acf,gcms
	mkdir -p out/beam-study
	$(BIN)/simulate data/scenes/beam.toml --study -o out/beam-study/beam.results.h5
	@echo "study of the falling beam ([study] of data/scenes/beam.toml): out/beam-study/study.csv, out/beam-study/study.svg"
	$(BIN)/reduce data/meshes/beam_tet10.msh -o out/beam_stress.h5 --modes 32 --interface left:rbe3 --interface right:rbe3 -E 2e8 --nu 0.3 --rho 1000 --for ffrf,ffrf-full --stress-modes
	for n in 4 8 16 32; do $(BIN)/reduce data/meshes/beam_tet10.msh -o out/beam_static$$n.h5 --modes $$n --interface left:rbe3 --interface right:rbe3 --static-modes left --static-modes right -E 2e8 --nu 0.3 --rho 1000 --stress-modes || exit 1; done
	mkdir -p out/beam-stress-study
	$(BIN)/simulate data/scenes/beam_stress.toml --study -o out/beam-stress-study/beam_stress.results.h5
	@echo "stress study of the falling beam ([study] of data/scenes/beam_stress.toml): out/beam-stress-study/study.csv, out/beam-stress-study/study.svg"
	$(BIN)/reduce data/meshes/rotor_hex8.msh -o out/rotor.h5 --modes 8 --interface left:rbe3 --interface right:rbe3
	$(BIN)/simulate data/scenes/rotor.toml -o out/rotor.results.h5
	$(BIN)/reduce data/meshes/block_hex8.msh -o out/conrod_cb.h5 --basis cb --modes 10 --interface left:rbe2 --interface right:rbe2 --material steel --for ffrf,ffrf-full
	$(BIN)/simulate data/scenes/slider_crank.toml -o out/slider_crank.results.h5
	$(BIN)/reduce data/meshes/block_hex8.msh -o out/chain_link.h5 --basis cb --interface left --interface right --modes 16
	$(BIN)/simulate data/scenes/chain.toml -o out/chain.results.h5
	$(MAKE) python
	$(PY) crates/python/examples/mode_sweep.py --out out/python-sweep

## All tests, release profile (heavy numerics). Python references are required here.
## The libraries and binaries are built first, with the same features as the tests (so nothing
## is compiled twice): the FMU's shared library, which the fmu_export tests package, and the
## binaries the CLI tests run. `cargo test` without `--all-targets` builds no test harness for
## binaries without tests (`test = false`) and runs the doc tests in the same call. Each
## package's integration tests are one binary (README.md, "Tests").
test: deps sysdeps-slepc lint
	$(CARGO) build --release --workspace --lib --bins
	FLEXBODY_REQUIRE_PYTHON=1 FLEXBODY_REQUIRE_SLEPC=1 $(CARGO) test --release --workspace
	$(MAKE) test-python

## The C interface (crates/capi): the committed header is cbindgen's, and the C test program
## (crates/capi/tests/c/pendulum.c, compiled with cc) equals `simulate` bit for bit. `make test`
## runs these tests within the workspace's; this target runs them alone.
.PHONY: test-c
test-c: sysdeps
	$(CARGO) test --release -p flexbody-capi

## The Python package `flexbody` (crates/python, PyO3 + maturin): build the wheel and install it
## into the venv, with the tools its tests, example and benchmark use.
PY_TOOLS := maturin>=1.9.4,<2 pytest matplotlib
WHEELS := $(or $(CARGO_TARGET_DIR),target)/wheels
python: deps
	$(VENV)/bin/pip install -q --disable-pip-version-check $(foreach p,$(PY_TOOLS),'$(p)')
	rm -f $(WHEELS)/flexbody-*.whl
	$(VENV)/bin/maturin build --release --quiet -m crates/python/Cargo.toml -i $(PY) -o $(WHEELS) --auditwheel skip
	$(VENV)/bin/pip install -q --disable-pip-version-check --force-reinstall --no-deps $(WHEELS)/flexbody-*.whl

## The Python package's tests (crates/python/tests) against the installed wheel and the CLI
## binaries. pytest fails on no tests collected (exit 5) and on a missing package (conftest).
test-python: python build
	FLEXBODY_BIN_DIR=$(abspath $(BIN)) $(PY) -m pytest -q -p no:cacheprovider crates/python/tests

## Stability suite (issue 6): every case, fast and long tier (old rows cleared first), then the report.
stability: sysdeps
	rm -rf target/stability
	$(CARGO) test --release --test stability -- --include-ignored
	$(MAKE) stability-report

## Long tier (not part of `make test`; README.md, "Tests"): the `#[ignore]`d long cases of the
## integration tests (the bundled pendulum study on the demo's own body, ≈ 180 s), the fuzz
## targets for 10 minutes each, and the stability suite with its long cases.
.PHONY: test-long
test-long: deps
	FLEXBODY_REQUIRE_PYTHON=1 $(CARGO) test --release --test integration -- --ignored study_bundled::
	FLEXBODY_FUZZ_SECONDS=600 $(CARGO) test --release -p flexbody-io --test integration _fuzz::
	$(MAKE) stability

## docs/stability.md from the rows in target/stability/.
stability-report:
	$(CARGO) run --release --bin stability-report -- -o docs/stability.md

lint: sysdeps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

fmt:
	$(CARGO) fmt --all

## Regenerate committed data.
meshes: pydeps
	$(PY) scripts/make-meshes.py

reference: pydeps
	$(PY) tests/reference/ngsolve_block.py data/meshes/block_tet10.msh --order 2 -o tests/reference/ngsolve_block_tet10.json
	$(PY) tests/reference/ngsolve_block.py data/meshes/block_tet4.msh --order 1 -o tests/reference/ngsolve_block_tet4.json
	$(PY) tests/reference/beam_theory.py -o tests/reference/beam_theory_block.json
	$(PY) tests/reference/exudyn_cb.py data/meshes/block_tet10.msh --modes 16 -o tests/reference/exudyn_cb_block.json
	$(CARGO) build --release -p flexbody-reduce --bin reduce
	$(PY) tests/reference/exudyn_pendulum.py --modes 8,16,32 --outdir tests/reference

## Benchmarks (not tests): write tables for BENCHMARKS.md.
bench: bench-reduce bench-cb bench-pendulum bench-full bench-rotor
bench-reduce: deps build
	$(CARGO) run --release --bin bench-reduce -- --out bench-out
bench-cb: deps build
	$(CARGO) run --release --bin bench-cb -- --out bench-out
bench-pendulum: deps build
	$(CARGO) run --release --bin bench-pendulum -- --out bench-out
bench-full: deps build
	$(CARGO) run --release --bin bench-full -- --out bench-out
bench-rotor: deps build
	$(CARGO) run --release --bin bench-rotor -- --out bench-out
## Python overhead (crates/python/bench/overhead.py): the pendulum stepped from Python against
## the CLI; writes the `## Python overhead` section of BENCHMARKS.md.
bench-python: python build
	FLEXBODY_BIN_DIR=$(abspath $(BIN)) $(PY) crates/python/bench/overhead.py --out bench-out/python --benchmarks BENCHMARKS.md
.PHONY: bench-slider-crank
bench-slider-crank: deps build
	$(CARGO) run --release --bin bench-slider-crank -- --out bench-out
.PHONY: bench-stress
bench-stress: deps build
	$(CARGO) run --release --bin bench-stress -- --out bench-out

clean-out:
	rm -rf out bench-out
