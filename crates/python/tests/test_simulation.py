"""flexbody.Simulation: runs of the bundled pendulum equal `simulate` bit for bit (run(),
step() in a loop, chunked with a progress callback), loads set between steps equal a table,
state and snapshots, the GIL released while stepping, and every mistake a flexbody.Error."""

import threading
import tomllib

import h5py
import numpy as np
import pytest

import flexbody
from conftest import SCENES, run_cli


@pytest.fixture(scope="module")
def pendulum(pendulum_body, tmp_path_factory):
    """The bundled scene file with its body path pointed at the body made here, and the
    results file `simulate` writes for it."""
    d = tmp_path_factory.mktemp("scene")
    path = d / "pendulum.toml"
    path.write_text((SCENES / "pendulum.toml").read_text()
                    .replace("../../out/pendulum.h5", str(pendulum_body.path)))
    results = d / "cli.results.h5"
    run_cli("simulate", path, "-o", results, "-q")
    return path, results


def cli_outputs(results):
    with h5py.File(results, "r") as f:
        out = {name: f["outputs"][name][...] for name in f["outputs"]}
        out["time"] = f["time"][...]
    return out


def assert_bitwise(outputs, cli):
    assert sorted(outputs) == sorted(cli)
    for name, ref in cli.items():
        got = np.asarray(outputs[name])
        assert got.shape == ref.shape, name
        assert np.array_equal(got, ref), f"{name}: max |diff| {np.max(np.abs(got - ref))}"


def test_run_equals_simulate_bit_for_bit(pendulum, tmp_path):
    path, results = pendulum
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    sim.run()
    assert sim.steps_taken == 1000 and sim.time == pytest.approx(1.0)
    cli = cli_outputs(results)
    assert_bitwise(sim.outputs(), cli)
    # and the results file it writes is simulate's
    mine = tmp_path / "py.results.h5"
    sim.write_results(mine)
    assert_bitwise(cli_outputs(mine), cli)
    with h5py.File(mine, "r") as f:
        assert f["summary"].attrs["status"] == "complete"


def test_step_loop_and_progress_equal_simulate(pendulum):
    path, results = pendulum
    cli = cli_outputs(results)
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    while sim.steps_taken < 1000:
        sim.step()
    assert_bitwise(sim.outputs(), cli)
    seen = []
    sim = flexbody.Simulation(flexbody.Scene.from_dict(tomllib.loads(path.read_text())))
    sim.run(progress=seen.append)
    assert_bitwise(sim.outputs(), cli)
    assert 50 <= len(seen) <= 101 and seen == sorted(seen) and seen[-1] == pytest.approx(1.0)
    # run(until) in pieces is the same run again
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    sim.run(until=0.25)
    assert sim.steps_taken == 250
    sim.run()
    assert_bitwise(sim.outputs(), cli)


def test_outputs_by_name(pendulum):
    path, results = pendulum
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    assert sim.output_names == ["tip", "tip_deflection"]
    assert sim.columns("tip") == ["x", "y", "z"] and sim.unit("tip") == "m"
    tip = sim.output("tip")
    assert tip.shape == (1, 3) and not tip.flags.writeable
    sim.run(until=0.01)
    assert sim.output("tip").shape == (11, 3) and sim.times.shape == (11,)
    assert np.array_equal(sim.latest("tip"), sim.output("tip")[-1])
    assert sim.latest("tip").shape == (3,)
    with pytest.raises(flexbody.InputError) as e:
        sim.output("nope")
    assert str(e.value) == 'unknown output "nope"; outputs: tip, tip_deflection'
    with pytest.raises(flexbody.InputError) as e:
        sim.latest("nope")
    assert str(e.value) == 'unknown output "nope"; outputs: tip, tip_deflection'


LOADED = """
[[force]]
name = "push"
kind = "point"
at = "arm#525"
table = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 200.0, 0.0]]
"""


def test_load_set_between_steps_equals_the_table(pendulum, tmp_path):
    """Co-simulation: the value f(t + h) set before each step reproduces the table bit for bit
    (generalized-α evaluates the load at the step's end)."""
    path, _ = pendulum
    scene = tmp_path / "loaded.toml"
    scene.write_text(path.read_text().split("\n[study]")[0] + LOADED)
    table = flexbody.Simulation(flexbody.Scene.from_toml(scene))
    table.run(until=0.2)
    cosim = flexbody.Simulation(flexbody.Scene.from_toml(scene))
    assert cosim.inputs == ["push.fx", "push.fy", "push.fz", "push.tx", "push.ty", "push.tz"]
    while cosim.steps_taken < 200:
        t_next = cosim.time + cosim.step_size  # the integrator's end time of the step
        cosim.set_load("push", force=[0.0, 200.0 * t_next, 0.0])
        cosim.step()
    assert cosim.input("push.fy") == pytest.approx(40.0)
    for name in ("tip", "tip_deflection"):
        assert np.array_equal(cosim.output(name), table.output(name)), name
    # and a load that differs moves the tip differently (the input is used)
    other = flexbody.Simulation(flexbody.Scene.from_toml(scene))
    other.set_input("push.fy", -500.0)
    other.run(until=0.2)
    assert not np.allclose(other.output("tip"), table.output("tip"))
    with pytest.raises(flexbody.InputError, match="not finite"):
        other.set_input("push.fy", float("nan"))
    with pytest.raises(flexbody.InputError, match="unknown input"):
        other.set_input("pull.fy", 1.0)


def test_state_and_snapshots(pendulum):
    path, _ = pendulum
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    sim.run(until=0.1)
    saved = sim.save()
    assert saved.time == pytest.approx(0.1)
    state = sim.state()
    for _ in range(20):
        sim.step()
    after = sim.state()
    sim.restore(saved)
    assert np.array_equal(sim.state()["q"], state["q"])
    for _ in range(20):
        sim.step()
    again = sim.state()
    for k in ("q", "v", "a", "lambda"):
        assert np.array_equal(again[k], after[k]), k
    # set_state restarts from the given coordinates and velocities
    sim.set_state(state["q"], np.zeros_like(state["v"]))
    assert np.array_equal(sim.state()["v"], np.zeros_like(state["v"]))
    bad = state["q"].copy()
    bad[0] = np.nan
    with pytest.raises(flexbody.InputError, match=r"q\[0\] is not finite"):
        sim.set_state(bad, state["v"])
    with pytest.raises(flexbody.InputError, match="coordinates"):
        sim.set_state(state["q"][:-1], state["v"])


def test_a_failed_step_then_every_call_is_a_state_error(pendulum):
    path, _ = pendulum
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    state = sim.state()
    v = state["v"].copy()
    v[:] = 1e12  # nothing converges from here
    sim.set_state(state["q"], v)
    with pytest.raises(flexbody.SimulationError) as first:
        for _ in range(10):
            sim.step()
    assert not isinstance(first.value, flexbody.StateError)
    assert sim.failure is not None
    with pytest.raises(flexbody.StateError) as later:
        sim.step()
    assert "the simulation failed at t = " in str(later.value)
    with pytest.raises(flexbody.StateError):
        sim.run()
    assert sim.output("tip").shape[0] >= 1  # the rows up to the failure stay readable


def test_scene_that_does_not_fit_its_body_gives_simulates_message(pendulum, tmp_path):
    path, _ = pendulum
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace('"arm:left"', '"arm:nosuch"'))
    proc = run_cli("simulate", bad, "-q", check=False)
    assert proc.returncode == 1
    cli = proc.stderr[len("error: "):].rstrip("\n")
    scene = flexbody.Scene.from_toml(bad)  # valid as a file; the body file has no 'nosuch'
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Simulation(scene)
    assert str(e.value) == cli and "nosuch" in cli


def test_the_gil_is_released_while_stepping(pendulum, tmp_path):
    """While a worker thread is inside run(), the main thread runs Python: it finds the
    simulation borrowed (RuntimeError, never a crash). With the GIL held during the steps the
    main thread could not run at all until run() returned."""
    path, _ = pendulum
    long = tmp_path / "long.toml"
    long.write_text(path.read_text().replace("end_time = 1.0", "end_time = 20.0"))
    sim = flexbody.Simulation(flexbody.Scene.from_toml(long))
    worker = threading.Thread(target=sim.run)
    busy = free = 0
    worker.start()
    while worker.is_alive():
        try:
            sim.time
            free += 1
        except RuntimeError as e:
            assert "borrowed" in str(e)
            busy += 1
    worker.join()
    assert sim.steps_taken == 20000
    assert busy > 0, (busy, free)


def test_an_exception_in_progress_stops_the_run_between_chunks(pendulum):
    path, results = pendulum
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))

    def stop_at_half(t):
        if t >= 0.5:
            raise KeyError("enough")

    with pytest.raises(KeyError, match="enough"):
        sim.run(progress=stop_at_half)
    assert 0.5 <= sim.time < 0.6 and sim.failure is None
    sim.run()  # and it goes on as if never stopped
    assert_bitwise(sim.outputs(), cli_outputs(results))


def test_a_drive_set_point_changed_between_steps_equals_a_steps_table():
    """The drive's set-point `hinge.velocity` of data/scenes/driven_arm.toml, changed at 0.05 s,
    gives the motion of the same scene whose drive is the equivalent `steps` table, bit for bit
    (docs/theory.md §14.9)."""
    path = SCENES / "driven_arm.toml"
    sim = flexbody.Simulation(flexbody.Scene.from_toml(path))
    assert "hinge.velocity" in sim.inputs
    assert sim.input("hinge.velocity") == 2.0
    while sim.steps_taken < 200:
        if sim.steps_taken == 50:
            sim.set_input("hinge.velocity", 3.0)
        sim.step()
    text = path.read_text().replace(
        "drive = { velocity = 2.0 }",
        'drive = { velocity = { profile = "steps", table = [[0.0, 2.0], [0.05, 3.0]] } }',
    )
    assert text != path.read_text()
    table = flexbody.Simulation(flexbody.Scene.from_dict(tomllib.loads(text), base_dir=SCENES))
    table.run()
    for name in ("tip", "motor"):
        assert np.array_equal(sim.output(name), table.output(name)), name
    assert abs(sim.output("motor")[-1][2] - 3.0) < 1e-4
    with pytest.raises(flexbody.InputError):
        sim.set_input("hinge.velocity", float("nan"))


def test_a_misspelt_input_or_output_name_names_the_closest():
    """Unknown names through Python: the facade's message with the closest spelling."""
    sim = flexbody.Simulation(flexbody.Scene.from_toml(SCENES / "driven_arm.toml"))
    with pytest.raises(flexbody.InputError) as e:
        sim.set_input("hinge.velocty", 1.0)
    assert str(e.value).startswith(
        'unknown input "hinge.velocty" (did you mean "hinge.velocity"?); inputs: push.fx, '
    )
    with pytest.raises(flexbody.InputError) as e:
        sim.output("motr")
    assert str(e.value) == 'unknown output "motr" (did you mean "motor"?); outputs: tip, motor'
