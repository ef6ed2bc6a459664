"""The README's example (crates/python/examples/mode_sweep.py) runs and its errors fall with
the mode count."""

import csv
import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "mode_sweep.py"


def test_mode_sweep_runs(tmp_path, pendulum_body):
    proc = subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path), "--modes",
                           "2,8", "--reference-modes", "16", "--end-time", "0.2",
                           "--body", str(pendulum_body.path)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert [r["modes"] for r in rows] == ["2", "8", "16"]
    errors = [float(r["error"]) for r in rows]
    assert errors[0] > errors[1] > 0 and errors[2] == 0
    assert (tmp_path / "sweep.png").stat().st_size > 1000
