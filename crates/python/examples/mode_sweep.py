"""Mode-count sweep of the bundled flexible pendulum from Python: the error of the tip against
a model with more modes, plotted against run time (matplotlib).

    python crates/python/examples/mode_sweep.py --out out/python-sweep

reduces data/meshes/block_tet10.msh to a Craig–Bampton body on 'left' (32 modes, as
`make demo` does), runs data/scenes/pendulum.toml with 2, 4, 8 and 16 of its modes and with
all 32 (the reference), and writes sweep.csv and sweep.png into --out. The error is
max over t of |tip − tip_ref| / max over t of |tip_ref − tip_ref(0)| (the tip's excursion).
"""

import argparse
import pathlib
import time

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

import numpy as np

import flexbody

ROOT = pathlib.Path(__file__).resolve().parents[3]


def run(scene: dict, modes: int):
    """Tip trajectory and wall time [s] of the pendulum with `modes` modes."""
    scene["body"][0]["modes"] = modes
    sim = flexbody.Simulation(flexbody.Scene.from_dict(scene))
    started = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - started
    return sim.output("tip"), wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "out" / "python-sweep")
    ap.add_argument("--modes", default="2,4,8,16", help="mode counts to compare")
    ap.add_argument("--reference-modes", type=int, default=32)
    ap.add_argument("--end-time", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--body", type=pathlib.Path, default=None,
                    help="an existing body file of the block (else it is reduced into --out)")
    args = ap.parse_args()
    args.out = args.out.resolve()
    args.out.mkdir(parents=True, exist_ok=True)

    if args.body:
        body = flexbody.Body.open(args.body)
    else:
        body = flexbody.reduce(ROOT / "data/meshes/block_tet10.msh", args.out / "pendulum.h5",
                               basis="cb", interface="left", modes=args.reference_modes)
    scene = tomllib.loads((ROOT / "data/scenes/pendulum.toml").read_text())
    scene["body"][0]["file"] = str(pathlib.Path(body.path).resolve())
    scene["simulation"]["end_time"] = args.end_time
    scene.pop("study", None)

    reference, ref_wall = run(scene, args.reference_modes)
    excursion = np.max(np.abs(reference - reference[0]))
    rows = []
    for m in [int(x) for x in args.modes.split(",")]:
        tip, wall = run(scene, m)
        rows.append((m, np.max(np.abs(tip - reference)) / excursion, wall))
    with open(args.out / "sweep.csv", "w") as f:
        f.write("modes,error,wall_time_s\n")
        for m, e, w in rows:
            f.write(f"{m},{e:.6e},{w:.6e}\n")
        f.write(f"{args.reference_modes},0,{ref_wall:.6e}\n")
    for m, e, w in rows:
        print(f"{m:3d} modes: error {e:.3e} of the tip's excursion, run time {w * 1e3:.1f} ms")
    print(f"{args.reference_modes:3d} modes (reference): run time {ref_wall * 1e3:.1f} ms")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog([w for _, _, w in rows], [e for _, e, _ in rows], "o-")
    for m, e, w in rows:
        ax.annotate(f"{m} modes", (w, e), textcoords="offset points", xytext=(5, 5))
    ax.set_xlabel("run time [s]")
    ax.set_ylabel(f"tip error / excursion (vs {args.reference_modes} modes)")
    ax.set_title("flexible pendulum: error against run time")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out / "sweep.png", dpi=120)
    print(f"wrote {args.out / 'sweep.csv'} and {args.out / 'sweep.png'}")


if __name__ == "__main__":
    main()
