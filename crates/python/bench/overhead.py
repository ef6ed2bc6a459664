"""Python overhead of flexbody.Simulation on the bundled flexible pendulum
(data/scenes/pendulum.toml: Craig–Bampton block, 16 modes, 1000 steps of 1 ms).

    python crates/python/bench/overhead.py --out bench-out/python --benchmarks BENCHMARKS.md

Measures, in the same run and on the same body file, the integration wall time per step of
  - the CLI: `simulate` (its results file's /summary@wall_time_s / steps),
  - Python `Simulation.step()` called in a Python loop (perf_counter around the loop),
  - Python `Simulation.run()` (perf_counter around the call),
each the median of --repeats runs, checks that the three give the same outputs bit for bit,
and writes the ratios as the `## Python overhead` section of BENCHMARKS.md (replaced in
place when present, else appended).
"""

import argparse
import os
import pathlib
import platform
import statistics
import subprocess
import time

import h5py
import numpy as np

import flexbody

ROOT = pathlib.Path(__file__).resolve().parents[3]
SECTION = "## Python overhead"


def cli_run(simulate, scene, out):
    subprocess.run([str(simulate), str(scene), "-o", str(out), "-q"], check=True)
    with h5py.File(out, "r") as f:
        s = f["summary"].attrs
        per_step = s["wall_time_s"] / s["steps"]
        tip = f["outputs/tip"][...]
    return per_step, tip


def step_loop(scene):
    sim = flexbody.Simulation(flexbody.Scene.from_toml(scene))
    n = round(sim.end_time / sim.step_size)
    started = time.perf_counter()
    while sim.steps_taken < n:
        sim.step()
    return (time.perf_counter() - started) / n, sim.output("tip")


def run_call(scene):
    sim = flexbody.Simulation(flexbody.Scene.from_toml(scene))
    n = round(sim.end_time / sim.step_size)
    started = time.perf_counter()
    sim.run()
    return (time.perf_counter() - started) / n, sim.output("tip")


def write_section(path: pathlib.Path, text: str):
    old = path.read_text() if path.exists() else ""
    start = old.find(SECTION + "\n")
    if start < 0:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        end = old.find("\n## ", start + len(SECTION))
        new = old[:start] + text + ("" if end < 0 else old[end:])
    path.write_text(new)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "bench-out" / "python")
    ap.add_argument("--benchmarks", type=pathlib.Path, default=None,
                    help="BENCHMARKS.md to write the section into")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    args.out = args.out.resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    bin_dir = pathlib.Path(os.environ.get("FLEXBODY_BIN_DIR", ROOT / "target" / "release"))
    simulate = bin_dir / "simulate"

    body = flexbody.reduce(ROOT / "data/meshes/block_tet10.msh", args.out / "pendulum.h5",
                           basis="cb", interface="left", modes=32)
    scene = args.out / "pendulum.toml"
    scene.write_text((ROOT / "data/scenes/pendulum.toml").read_text()
                     .replace("../../out/pendulum.h5", str(pathlib.Path(body.path).resolve())))

    rows = {"cli": [], "step": [], "run": []}
    tips = {}
    for i in range(args.repeats):  # interleaved, so that machine load hits all three alike
        t, tips["cli"] = cli_run(simulate, scene, args.out / "cli.results.h5")
        rows["cli"].append(t)
        t, tips["step"] = step_loop(scene)
        rows["step"].append(t)
        t, tips["run"] = run_call(scene)
        rows["run"].append(t)
    for k in ("step", "run"):
        assert np.array_equal(tips[k], tips["cli"]), f"{k} differs from the CLI"
    med = {k: statistics.median(v) for k, v in rows.items()}
    low = {k: min(v) for k, v in rows.items()}
    us = lambda x: f"{x * 1e6:.1f}"  # noqa: E731
    text = f"""{SECTION}

`make bench-python` (crates/python/bench/overhead.py): the bundled flexible pendulum
(data/scenes/pendulum.toml, Craig–Bampton block_tet10 body, 16 modes, 1000 steps of 1 ms) run
by the `simulate` binary and from Python through `flexbody.Simulation` on the same body file,
interleaved, {args.repeats} times each. Per-step wall time of the integration (CLI: the results
file's `wall_time_s` / steps; Python: `time.perf_counter` around the loop or the call, so the
Python side also pays the calls). The three runs give the same tip trajectory bit for bit.
Machine: {platform.machine()}, {os.cpu_count()} cores, shared with other jobs.

| run | median µs per step | fastest µs per step | ratio to the CLI: median | fastest |
|---|---|---|---|---|
| `simulate` (CLI) | {us(med['cli'])} | {us(low['cli'])} | 1.00 | 1.00 |
| `Simulation.step()` in a Python loop | {us(med['step'])} | {us(low['step'])} | {med['step'] / med['cli']:.2f} | {low['step'] / low['cli']:.2f} |
| `Simulation.run()` | {us(med['run'])} | {us(low['run'])} | {med['run'] / med['cli']:.2f} | {low['run'] / low['cli']:.2f} |

Each `step()` call releases and re-acquires the GIL and crosses the PyO3 boundary once;
`run()` steps in about 100 chunks without the GIL (a progress callback and Ctrl-C are served
between chunks).
"""
    print(text)
    (args.out / "python_overhead.md").write_text(text)
    if args.benchmarks:
        write_section(args.benchmarks, text)
        print(f"wrote the section into {args.benchmarks}")


if __name__ == "__main__":
    main()
