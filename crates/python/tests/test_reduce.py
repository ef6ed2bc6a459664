"""flexbody.reduce against the `reduce` command: the same options give the same body file bit
for bit, the same mistakes the same messages; in-memory matrices (scipy sparse and NumPy) give
the body that the command makes from the same matrices in files."""

import h5py
import numpy as np
import pytest
import scipy.io
import scipy.sparse

import flexbody
from conftest import MESHES, run_cli

DATASETS = ("modes/basis", "modes/frequencies_hz", "modes/eigenvalues", "reduced/mass",
            "reduced/stiffness", "invariants/ffrf/psi_psi", "invariants/ffrf/x_psi")


def assert_same_datasets(a, b, names=DATASETS):
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for name in names:
            x, y = fa[name][...], fb[name][...]
            assert x.shape == y.shape and np.array_equal(x, y), name


def cli_error(*args) -> str:
    """The message `reduce` prints after `reduce: error: ` (exit code 2)."""
    proc = run_cli("reduce", *args, check=False)
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith("reduce: error: "), proc.stderr
    return line[len("reduce: error: "):]


def test_same_options_same_file_as_the_command(hex8_body, tmp_path):
    out = tmp_path / "cli.h5"
    run_cli("reduce", MESHES / "block_hex8.msh", "-o", out, "--basis", "cb", "--interface",
            "left", "--interface", "right:rbe3", "--modes", "6", "--for",
            "ffrf,ffrf-lumped,ffrf-full")
    assert_same_datasets(hex8_body.path, out, DATASETS + (
        "invariants/ffrf_lumped/nodal_masses", "fe/stiffness/data", "fe/mass_scalar/data"))


def test_keyword_forms(tmp_path):
    # a list for --for, a path object, E/nu/rho, a flag
    body = flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "a.h5", modes=4,
                           for_=["ffrf", "acf"], E=7e10, nu=0.33, rho=2700.0,
                           keep_all_static=False, weight_rule="equal")
    assert body.uses == ["ffrf", "acf"]
    assert body.materials["block"] == {"E": 7e10, "nu": 0.33, "rho": 2700.0}
    assert "E = 7e10 Pa" in body.summary


def test_pipeline_message_is_the_commands(tmp_path):
    cli = cli_error(MESHES / "block_hex8.msh", "-o", tmp_path / "x.h5", "--basis", "cb",
                    "--interface", "nosuch")
    with pytest.raises(flexbody.ReduceError) as e:
        flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "x.h5", basis="cb",
                        interface="nosuch")
    assert str(e.value) == cli
    assert "nosuch" in cli


def test_missing_mesh_and_nan_material_messages_are_the_commands(tmp_path):
    missing = tmp_path / "absent.msh"
    cli = cli_error(missing, "-o", tmp_path / "x.h5")
    with pytest.raises(flexbody.ReduceError) as e:
        flexbody.reduce(missing, tmp_path / "x.h5")
    assert str(e.value) == cli and "absent.msh" in cli
    cli = cli_error(MESHES / "block_hex8.msh", "-o", tmp_path / "x.h5", "-E", "nan")
    with pytest.raises(flexbody.ReduceError) as e:
        flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "x.h5", E=float("nan"))
    assert str(e.value) == cli
    assert not (tmp_path / "x.h5").exists()


def test_unknown_keyword_and_bad_choice_name_the_option(tmp_path):
    with pytest.raises(flexbody.ReduceError, match="--colour") as e:
        flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "x.h5", colour="red")
    assert "tip: to pass" not in str(e.value)
    with pytest.raises(flexbody.ReduceError, match="invalid value 'nope' for '--basis"):
        flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "x.h5", basis="nope")
    assert issubclass(flexbody.ReduceError, flexbody.Error)


def exported(tmp_path, mesh="block_hex8.msh"):
    """M̄, K̄ (scipy), nodes and node sets exported by `reduce --export-matrices`."""
    d = tmp_path / "fe"
    run_cli("reduce", MESHES / mesh, "-o", tmp_path / "mesh.h5", "--modes", "4",
            "--export-matrices", d)
    mass = scipy.sparse.csr_array(scipy.io.mmread(d / "mass.mtx"))
    stiffness = scipy.sparse.csr_array(scipy.io.mmread(d / "stiffness.mtx"))
    nodes = np.loadtxt(d / "nodes.csv", delimiter=",", skiprows=1)
    sets = {}
    for line in (d / "sets.csv").read_text().splitlines()[1:]:
        name, node = line.split(",")
        sets.setdefault(name, []).append(int(node))
    return d, mass, stiffness, nodes, sets


def test_in_memory_matrices_equal_the_commands_matrix_files(tmp_path):
    d, mass, stiffness, nodes, sets = exported(tmp_path)
    cli = tmp_path / "cli.h5"
    run_cli("reduce", "--mass", d / "mass.mtx", "--stiffness", d / "stiffness.mtx", "--nodes",
            d / "nodes.csv", "--node-sets", d / "sets.csv", "-o", cli, "--modes", "6",
            "--basis", "cb", "--interface", "left", "--interface", "right:rbe3")
    opts = dict(modes=6, basis="cb", interface=["left", "right:rbe3"])
    sparse = flexbody.reduce((mass, stiffness, nodes, sets), tmp_path / "sparse.h5", **opts)
    assert_same_datasets(sparse.path, cli)
    # a dense array keeps its non-zeros only: equal to the sparse matrices without their
    # stored zeros (the pattern steers the factorisation's ordering, hence the round-off)
    dense = flexbody.reduce({"mass": mass.toarray(), "stiffness": stiffness.toarray(),
                             "nodes": nodes, "node_sets": sets}, tmp_path / "dense.h5", **opts)
    pruned = []
    for a in (mass, stiffness):
        a = a.copy()
        a.eliminate_zeros()
        pruned.append(a)
    nz = flexbody.reduce((*pruned, nodes, sets), tmp_path / "nz.h5", **opts)
    assert_same_datasets(dense.path, nz.path)
    np.testing.assert_allclose(dense.frequencies, sparse.frequencies, rtol=1e-10)
    # and the external route reproduces the mesh route's frequencies (same matrices; external
    # sets have equal interface weights)
    mesh = flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "m.h5", weight_rule="equal",
                           **opts)
    np.testing.assert_allclose(dense.frequencies, mesh.frequencies, rtol=1e-9)


def test_node_set_weights_are_the_interface_weights(tmp_path):
    _, mass, stiffness, nodes, sets = exported(tmp_path)
    right = np.array(sets["right"])
    w = 1.0 + np.arange(len(right), dtype=float)
    body = flexbody.reduce((mass, stiffness, nodes, {"left": sets["left"], "right": (right, w)}),
                           tmp_path / "w.h5", modes=4, basis="cb",
                           interface=["left", "right:rbe3"])
    i = body.interfaces["right"]
    order = np.argsort(right)
    np.testing.assert_allclose(i["weights"], (w / w.sum())[order], rtol=1e-15)
    assert i["weight_rule"] == "file"


def test_bad_matrices_are_refused(tmp_path):
    _, mass, stiffness, nodes, sets = exported(tmp_path)
    bad = mass.toarray()
    bad[3, 3] = np.nan
    with pytest.raises(flexbody.InputError, match=r"mass matrix entry \(3, 3\) is NaN"):
        flexbody.reduce((bad, stiffness, nodes), tmp_path / "x.h5", modes=4)
    with pytest.raises(flexbody.InputError, match="unknown key 'weights'"):
        flexbody.reduce({"mass": mass, "stiffness": stiffness, "nodes": nodes, "weights": 1},
                        tmp_path / "x.h5")
    with pytest.raises(flexbody.InputError, match=r"\(n, 3\)"):
        flexbody.reduce((mass, stiffness, nodes[:, :2]), tmp_path / "x.h5")
    # a structure check of the command: K̄ that does not annihilate the rigid motions
    k = stiffness + scipy.sparse.identity(stiffness.shape[0]) * 1e9
    with pytest.raises(flexbody.ReduceError, match="rigid"):
        flexbody.reduce((mass, k, nodes), tmp_path / "x.h5", modes=4)
    # mesh-only options are refused with external matrices, as on the command line
    with pytest.raises(flexbody.ReduceError, match="--material"):
        flexbody.reduce((mass, stiffness, nodes), tmp_path / "x.h5", material="steel")


def test_quiet_may_be_given(tmp_path):
    body = flexbody.reduce(MESHES / "block_hex8.msh", tmp_path / "q.h5", modes=4, quiet=True)
    assert body.frequencies.shape[0] >= 4
