"""Scene.from_toml and Scene.from_dict: the scene reader's schema and messages, the same as
`simulate` prints them."""

import tomllib

import pytest

import flexbody
from conftest import SCENES, run_cli


def simulate_error(scene) -> str:
    """The message `simulate` prints after `error: ` for a bad scene (exit code 1)."""
    proc = run_cli("simulate", scene, "-q", check=False)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("error: "), proc.stderr
    return proc.stderr[len("error: "):].rstrip("\n")


def pendulum_text(body_path) -> str:
    text = (SCENES / "pendulum.toml").read_text()
    return text.replace("../../out/pendulum.h5", str(body_path))


def test_bundled_scene_from_toml_and_from_dict(pendulum_body, tmp_path):
    path = tmp_path / "pendulum.toml"
    path.write_text(pendulum_text(pendulum_body.path))
    scene = flexbody.Scene.from_toml(path)
    assert scene.bodies == ["arm"] and scene.joints == ["hinge"]
    assert scene.outputs == ["tip", "tip_deflection"] and scene.end_time == 1.0
    d = tomllib.loads(path.read_text())
    same = flexbody.Scene.from_dict(d)
    assert same.bodies == scene.bodies and same.outputs == scene.outputs
    # the dict's TOML text reads back to the same dict
    assert tomllib.loads(same.toml) == d


def test_unknown_key_message_is_simulates(pendulum_body, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(pendulum_text(pendulum_body.path).replace("rho_inf = 0.8", "rho_infinity = 0.8"))
    cli = simulate_error(path)
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Scene.from_toml(path)
    assert str(e.value) == cli
    assert "unknown key `rho_infinity`" in cli and f"{path}:" in cli


def test_a_misspelt_formulation_names_the_closest(tmp_path):
    path = tmp_path / "arm.toml"
    text = (SCENES / "driven_arm.toml").read_text()
    path.write_text(text.replace('formulation = "rigid"', 'formulation = "rigdi"'))
    cli = simulate_error(path)
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Scene.from_toml(path)
    assert str(e.value) == cli
    assert 'unknown formulation "rigdi" (did you mean "rigid"?); available: ' in cli


def test_missing_files_messages_are_simulates(pendulum_body, tmp_path):
    absent = tmp_path / "absent.toml"
    cli = simulate_error(absent)
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Scene.from_toml(absent)
    assert str(e.value) == cli
    path = tmp_path / "nobody.toml"
    path.write_text(pendulum_text(tmp_path / "no_body.h5"))
    cli = simulate_error(path)
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Scene.from_toml(path)
    assert str(e.value) == cli and "no_body.h5" in cli


def test_dict_messages_are_the_readers_with_the_line(pendulum_body):
    d = tomllib.loads(pendulum_text(pendulum_body.path))
    d["simulation"]["colour"] = "red"
    with pytest.raises(flexbody.SceneError) as e:
        flexbody.Scene.from_dict(d)
    msg = str(e.value)
    assert "<dict>:" in msg and "unknown key `colour`" in msg
    assert 'colour = "red"' in msg  # the line of the TOML written from the dict
    d["simulation"].pop("colour")
    d["simulation"]["step"] = float("nan")
    with pytest.raises(flexbody.SceneError, match="step"):
        flexbody.Scene.from_dict(d)


def test_dict_values_python_cannot_write_are_input_errors(pendulum_body):
    d = tomllib.loads(pendulum_text(pendulum_body.path))
    d["simulation"]["gravity"] = None
    with pytest.raises(flexbody.InputError, match=r"simulation\.gravity is None"):
        flexbody.Scene.from_dict(d)
    d["simulation"]["gravity"] = [0.0, object(), 0.0]
    with pytest.raises(flexbody.InputError, match=r"simulation\.gravity\[1\]"):
        flexbody.Scene.from_dict(d)


def test_numpy_values_are_accepted(pendulum_body):
    import numpy as np

    d = tomllib.loads(pendulum_text(pendulum_body.path))
    d["simulation"]["gravity"] = np.array([0.0, -9.81, 0.0])
    d["simulation"]["step"] = np.float64(1e-3)
    d["body"][0]["modes"] = np.int64(16)
    scene = flexbody.Scene.from_dict(d)
    assert scene.bodies == ["arm"]
