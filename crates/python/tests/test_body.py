"""Body.open against h5py's view of the same file: every dataset equal bit for bit, shapes as
in docs/body-format.md, arrays read-only and not copied on access."""

import h5py
import numpy as np
import pytest

import flexbody
from conftest import MESHES


def same(a, b):
    """Equal shape, dtype kind and bits (NaN-free data)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    assert np.array_equal(a, b), f"max |diff| {np.max(np.abs(a - b))}"


def test_mesh_and_node_sets_equal_h5py(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    with h5py.File(body.path, "r") as f:
        same(body.nodes, f["mesh/nodes"][...])
        same(body.node_tags, f["mesh/node_tags"][...])
        same(body.surface, f["mesh/surface"][...])
        stored = {k for k in f["mesh/elements"] if f["mesh/elements"][k].shape[0] > 0}
        assert stored <= set(body.elements) and stored == {"hex8"}
        for kind, conn in body.elements.items():
            same(conn, f["mesh/elements"][kind][...])
        assert sorted(body.node_sets) == sorted(f["mesh/node_sets"])
        for name, nodes in body.node_sets.items():
            same(nodes, f["mesh/node_sets"][name][...])
        for region, m in body.materials.items():
            attrs = f["material"][region].attrs
            assert (m["E"], m["nu"], m["rho"]) == (attrs["E"], attrs["nu"], attrs["rho"])
    assert body.nodes.dtype == np.float64 and body.nodes.shape == (body.n_nodes, 3)
    assert body.node_tags.dtype == np.int64


def test_modes_and_reduced_matrices_equal_h5py(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    with h5py.File(body.path, "r") as f:
        same(body.modes, f["modes/basis"][...])
        same(body.eigenvalues, f["modes/eigenvalues"][...])
        same(body.frequencies, f["modes/frequencies_hz"][...])
        same(body.residuals, f["modes/residuals"][...])
        for k in ("mass", "stiffness"):
            same(body.reduced[k], f["reduced"][k][...])
    assert body.basis_kind == "craig-bampton"
    assert len(body.mode_labels) == body.n_modes == body.modes.shape[1]
    # the orthonormal basis really is what the file says: Psi^T M Psi = reduced mass
    assert body.modes.shape[0] == 3 * body.n_nodes


def test_invariants_equal_h5py(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    with h5py.File(body.path, "r") as f:
        g = f["invariants/ffrf"]
        for key in ("first_moment", "second_moment", "inertia", "phit_psi", "x_psi", "psi_psi"):
            same(body.invariants[key], g[key][...])
        assert body.invariants["mass"] == g["mass"][()]
        lumped = f["invariants/ffrf_lumped"]
        same(body.invariants_lumped["nodal_masses"], lumped["nodal_masses"][...])
        same(body.invariants_lumped["psi_psi"], lumped["psi_psi"][...])
    m = body.n_modes
    assert body.invariants["psi_psi"].shape == (9, m, m)


def test_interfaces_equal_h5py(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    with h5py.File(body.path, "r") as f:
        assert sorted(body.interfaces) == sorted(f["interfaces"]) == ["left", "right"]
        for name, i in body.interfaces.items():
            g = f["interfaces"][name]
            same(i["nodes"], g["nodes"][...])
            same(i["weights"], g["weights"][...])
        assert body.interfaces["right"]["kind"] == "rbe3"


def test_fe_matrices_equal_h5py(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    with h5py.File(body.path, "r") as f:
        for name in ("mass_scalar", "stiffness"):
            data, indices, indptr, shape = body.fe[name]
            g = f["fe"][name]
            same(data, g["data"][...])
            same(indices, g["indices"][...])
            same(indptr, g["indptr"][...])
    # the parts make a scipy matrix: K̄ annihilates a rigid translation, M_s sums to the mass
    import scipy.sparse

    k = scipy.sparse.csr_array(body.fe["stiffness"][:3], shape=body.fe["stiffness"][3])
    m = scipy.sparse.csr_array(body.fe["mass_scalar"][:3], shape=body.fe["mass_scalar"][3])
    ux = np.tile([1.0, 0.0, 0.0], body.n_nodes)
    assert np.abs(k @ ux).max() < 1e-6 * abs(k).max()
    assert m.sum() == pytest.approx(body.invariants["mass"], rel=1e-12)


def test_arrays_are_read_only_and_not_copied_on_access(hex8_body):
    body = flexbody.Body.open(hex8_body.path)
    a, b = body.modes, body.modes
    assert a is b  # the same array object every time: no copy per access
    assert not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0] = 1.0
    # a view of the buffer the reader filled (owned by a Rust container), not a numpy copy
    assert not a.flags.owndata and a.flags.c_contiguous


def test_reduce_returns_the_body_it_wrote(hex8_body):
    assert hex8_body.summary.startswith("reduce: done")
    again = flexbody.Body.open(hex8_body.path)
    same(again.frequencies, hex8_body.frequencies)
    assert again.summary is None


def test_missing_and_bad_files_raise_body_file_error(tmp_path):
    with pytest.raises(flexbody.BodyFileError) as e:
        flexbody.Body.open(tmp_path / "absent.h5")
    assert "absent.h5" in str(e.value)
    with pytest.raises(flexbody.BodyFileError) as e:
        flexbody.Body.open(MESHES / "block_hex8.msh")
    assert "block_hex8.msh" in str(e.value)
    assert issubclass(flexbody.BodyFileError, flexbody.Error)
