#!/usr/bin/env python3
"""Peer timings for the free-free eigen benchmark: NGSolve assembly + scipy/NGSolve eigensolvers.

On one Gmsh tet4/tet10 mesh (order 1 / 2 from the file), steel E = 2.1e11 Pa, nu = 0.3,
rho = 7850 kg/m^3, this measures (wall time per phase, each solver phase in its own forked
process with a timeout so nothing can hang):

  (a) NGSolve assembly of K and M (VectorH1, order from the file) and export to scipy CSR;
  (b) scipy.sparse.linalg.eigsh(K, k=modes+6, M=M, sigma<0, which="LM"): shift-invert with the
      default SuperLU factorisation (the common peer path);
  (c) eigsh with OPinv = NGSolve sparse Cholesky of K - sigma M (`Inverse(inverse="sparsecholesky")`)
      applied through numpy vectors (the best peer path); K, M for eigsh are the same NGSolve
      matrices exported to CSR, so the DOF numbering is identical;
  (d) optionally (--pinvit) NGSolve's PINVIT with the same Cholesky as preconditioner.

Six rigid modes are checked (exactly six |lambda| < 1e-6 lambda_7) and dropped; the first `modes`
elastic frequencies (Hz) of each path are recorded so a benchmark can compare them to its own.

Threads: --threads N sets OMP/OpenBLAS/MKL thread counts before numpy is imported and runs NGSolve
inside TaskManager with N threads when N > 1; SuperLU is single-threaded in any case. Peak RSS is
each phase process's ru_maxrss (it includes the parent's memory at fork: mesh, K, M).

Usage:
    .venv/bin/python benches/peers/eigen_peers.py data/meshes/block_tet10.msh --modes 20 --json out.json
"""
import argparse
import os
import sys


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", help="Gmsh MSH 4.1 tet4 or tet10 mesh of the block")
    p.add_argument("--modes", type=int, default=20, help="elastic modes (default 20; 6 rigid added)")
    p.add_argument("--json", required=True, help="output JSON path")
    p.add_argument("--threads", type=int, default=1, help="threads for NGSolve/BLAS (default 1)")
    p.add_argument("--shift-hz", type=float, default=100.0,
                   help="shift sigma = -(2 pi f)^2, f in Hz (default 100; K - sigma M is SPD)")
    p.add_argument("--timeout", type=float, default=1800.0, help="timeout per solver phase in s (default 1800)")
    p.add_argument("--skip-superlu-above", type=int, default=None, metavar="NDOF",
                   help="skip (b) when ndof > NDOF (reported as skipped)")
    p.add_argument("--mem-limit-gb", type=float, default=12.0,
                   help="address-space limit of each solver phase process in GiB (default 12): a phase "
                        "that needs more fails with MemoryError instead of exhausting the machine")
    p.add_argument("--pinvit", action="store_true", help="also run (d) NGSolve PINVIT")
    p.add_argument("--pinvit-maxit", type=int, default=60, help="PINVIT iterations (default 60)")
    a = p.parse_args(argv)
    if a.modes < 1 or a.threads < 1 or a.timeout <= 0 or a.shift_hz <= 0:
        p.error("--modes, --threads, --timeout and --shift-hz must be positive")
    return a


ARGS = parse(sys.argv[1:]) if __name__ == "__main__" else None
if ARGS is not None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(ARGS.threads)

import json  # noqa: E402
import multiprocessing as mp  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from contextlib import nullcontext  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "reference"))
import ngsolve_block as nb  # noqa: E402

N_RIGID = 6


def peak_rss_mb():
    """Peak resident set size of this process in MiB (Linux ru_maxrss is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def tasks(threads):
    """NGSolve TaskManager context for threads > 1, else a no-op (sequential NGSolve)."""
    if threads > 1:
        import ngsolve as ng

        ng.SetNumThreads(threads)
        return ng.TaskManager()
    return nullcontext()


def elastic_hz(lams, n_modes):
    """Drop exactly six rigid modes and return (first n_modes elastic Hz, rigid eigenvalues)."""
    lams = np.sort(np.asarray(lams))
    gap = lams[N_RIGID]
    n_small = int(np.sum(np.abs(lams) < 1e-6 * gap))
    if n_small != N_RIGID:
        raise RuntimeError(f"expected exactly {N_RIGID} rigid modes, found {n_small} (lowest {lams[:N_RIGID + 1]})")
    return nb.to_hz(lams[N_RIGID:N_RIGID + n_modes]).tolist(), lams[:N_RIGID].tolist()


def run_in_child(fn, timeout, mem_limit_gb):
    """Run fn() in a forked process (address space capped at mem_limit_gb GiB); returns its dict,
    or a status dict on timeout/error."""
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)

    def target():
        try:
            cap = int(mem_limit_gb * 2**30)
            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
            out = fn()
            out["status"] = "ok"
        except Exception as e:  # reported, not raised: one failing peer must not stop the others
            out = {"status": "error", "error": f"{type(e).__name__}: {e}", "trace": traceback.format_exc()}
        out["peak_rss_mb"] = peak_rss_mb()
        send.send(out)
        send.close()

    t0 = time.perf_counter()
    proc = ctx.Process(target=target, daemon=True)
    proc.start()
    send.close()
    if not recv.poll(timeout):
        proc.terminate()
        proc.join(10)
        if proc.is_alive():
            proc.kill()
            proc.join()
        return {"status": "timeout", "timeout_s": timeout, "wall_s_until_killed": time.perf_counter() - t0}
    try:
        out = recv.recv()
    except EOFError:
        out = None
    proc.join()
    if out is None:
        return {"status": "error", "error": f"phase process died with exit code {proc.exitcode}"}
    return out


def main(a):
    import ngsolve as ng

    t_total = time.perf_counter()
    res = {"mesh": os.path.relpath(os.path.abspath(a.mesh), os.getcwd()), "mesh_sha256": nb.sha256_of(a.mesh),
           "threads": a.threads, "n_modes": a.modes, "n_rigid": N_RIGID, "timeout_s": a.timeout,
           "mem_limit_gb": a.mem_limit_gb, "phases": {}, "peers": {}}
    ph = res["phases"]

    t = time.perf_counter()
    data = nb.read_block_mesh(a.mesh)
    mesh = nb.build_ngsolve_mesh(data)
    ph["read_mesh_and_build_ngsolve_mesh_s"] = time.perf_counter() - t
    order = 1 if data["gmsh_type"] == nb.GMSH_TET4 else 2
    lam_, mu_ = nb.lame(nb.MATERIAL)
    fes = ng.VectorH1(mesh, order=order)
    u, v = fes.TnT()
    eps = ng.Sym(ng.Grad(u)), ng.Sym(ng.Grad(v))
    k = ng.BilinearForm(fes, symmetric=True)
    k += ng.InnerProduct(2 * mu_ * eps[0] + lam_ * ng.Trace(eps[0]) * ng.Id(3), eps[1]) * ng.dx
    m = ng.BilinearForm(fes, symmetric=True)
    m += nb.MATERIAL["rho_kg_m3"] * u * v * ng.dx
    with tasks(a.threads):
        t = time.perf_counter()
        k.Assemble()
        ph["assemble_K_s"] = time.perf_counter() - t
        t = time.perf_counter()
        m.Assemble()
        ph["assemble_M_s"] = time.perf_counter() - t
    t = time.perf_counter()
    K, M = nb.to_csr(k.mat), nb.to_csr(m.mat)
    ph["export_csr_s"] = time.perf_counter() - t
    ph["peak_rss_after_assembly_mb"] = peak_rss_mb()
    ndof = fes.ndof
    res.update({"order": order, "ndof": ndof, "n_nodes": data["n_file_nodes"], "n_tets": len(data["tets"]),
                "nnz_full": int(K.nnz)})
    sigma = -((2 * np.pi * a.shift_hz) ** 2)
    res["sigma_rad2_s2"] = sigma
    nev = a.modes + N_RIGID
    print(f"{res['mesh']}: order {order}, {ndof} DOF, nnz {K.nnz}; assembly K {ph['assemble_K_s']:.2f} s, "
          f"M {ph['assemble_M_s']:.2f} s, export {ph['export_csr_s']:.2f} s", flush=True)

    # (b) scipy eigsh, shift-invert with its default SuperLU.
    def superlu():
        t0 = time.perf_counter()
        lam, _ = spla.eigsh(K, k=nev, M=M, sigma=sigma, which="LM")
        wall = time.perf_counter() - t0
        hz, rigid = elastic_hz(lam, a.modes)
        return {"wall_s": wall, "freqs_hz": hz, "rigid_eigenvalues": rigid}

    if a.skip_superlu_above is not None and ndof > a.skip_superlu_above:
        res["peers"]["scipy_eigsh_superlu"] = {"status": "skipped", "reason": f"ndof {ndof} > --skip-superlu-above {a.skip_superlu_above}"}
    else:
        res["peers"]["scipy_eigsh_superlu"] = run_in_child(superlu, a.timeout, a.mem_limit_gb)
    print("(b) scipy eigsh SuperLU:", summary(res["peers"]["scipy_eigsh_superlu"]), flush=True)

    # (c) eigsh with OPinv = NGSolve sparse Cholesky of K - sigma M.
    def shifted_cholesky():
        t0 = time.perf_counter()
        ks = k.mat.CreateMatrix()
        if k.mat.nze != m.mat.nze:
            raise RuntimeError("K and M sparsity patterns differ")
        ks.AsVector().data = k.mat.AsVector() - sigma * m.mat.AsVector()
        with tasks(a.threads):
            inv = ks.Inverse(fes.FreeDofs(), inverse="sparsecholesky")
        t_fact = time.perf_counter() - t0
        bv, xv = ks.CreateColVector(), ks.CreateColVector()
        n_solves = [0]

        def solve(x):
            bv.FV().NumPy()[:] = np.ravel(x)
            xv.data = inv * bv
            n_solves[0] += 1
            return xv.FV().NumPy().copy()

        op = spla.LinearOperator((ndof, ndof), matvec=solve, dtype=np.float64)
        t1 = time.perf_counter()
        with tasks(a.threads):  # one thread pool for all solves (entering it per solve is costly)
            lam, _ = spla.eigsh(K, k=nev, M=M, sigma=sigma, which="LM", OPinv=op)
        t_eig = time.perf_counter() - t1
        hz, rigid = elastic_hz(lam, a.modes)
        out = {"factor_s": t_fact, "eigsh_s": t_eig, "wall_s": t_fact + t_eig, "n_solves": n_solves[0],
               "freqs_hz": hz, "rigid_eigenvalues": rigid}
        if a.pinvit:
            out["pinvit"] = pinvit(ng, k, m, inv, nev, a)
        return out

    res["peers"]["scipy_eigsh_ngsolve_cholesky"] = run_in_child(shifted_cholesky, a.timeout, a.mem_limit_gb)
    c = res["peers"]["scipy_eigsh_ngsolve_cholesky"]
    print("(c) eigsh + NGSolve sparsecholesky:", summary(c), flush=True)
    if "pinvit" in c:
        res["peers"]["ngsolve_pinvit"] = c.pop("pinvit")
        res["peers"]["ngsolve_pinvit"]["peak_rss_mb"] = c["peak_rss_mb"]  # shared process with (c)
        print("(d) NGSolve PINVIT:", summary(res["peers"]["ngsolve_pinvit"]), flush=True)

    ref = c.get("freqs_hz")
    if ref:
        for name, r in res["peers"].items():
            if r.get("freqs_hz") and name != "scipy_eigsh_ngsolve_cholesky":
                r["max_rel_diff_to_cholesky_path"] = float(np.max(np.abs(np.array(r["freqs_hz"]) / np.array(ref) - 1)))
    res["versions"] = {"ngsolve": ng.__version__, "scipy": scipy.__version__, "numpy": np.__version__,
                       "python": platform.python_version()}
    res["machine"] = {"cpu": cpu_model(), "logical_cpus": os.cpu_count(), "platform": platform.platform()}
    res["total_wall_s"] = time.perf_counter() - t_total
    res["command"] = "python " + " ".join(sys.argv)
    with open(a.json, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(f"-> {a.json} ({res['total_wall_s']:.1f} s)")
    return 0


def pinvit(ng, k, m, inv, nev, a):
    """NGSolve PINVIT (lowest nev eigenpairs) preconditioned with the shifted Cholesky."""
    from ngsolve.solvers import PINVIT

    t0 = time.perf_counter()
    with tasks(a.threads):
        lams, _ = PINVIT(k.mat, m.mat, pre=inv, num=nev, maxit=a.pinvit_maxit, printrates=False, GramSchmidt=True)
    wall = time.perf_counter() - t0
    hz, rigid = elastic_hz(list(lams), a.modes)
    return {"status": "ok", "wall_s": wall, "maxit": a.pinvit_maxit, "freqs_hz": hz, "rigid_eigenvalues": rigid,
            "note": "runs inside phase (c)'s process after its eigsh; PINVIT stops after maxit, no tolerance"}


def summary(r):
    """One-line status of a peer phase."""
    if r.get("status") != "ok":
        return f"{r.get('status')}: {r.get('reason') or r.get('error') or r.get('timeout_s')}"
    f = r["freqs_hz"]
    return f"{r['wall_s']:.2f} s, f1 {f[0]:.4f} Hz, f{len(f)} {f[-1]:.4f} Hz, peak RSS {r.get('peak_rss_mb', 0):.0f} MiB"


def cpu_model():
    """CPU model name from /proc/cpuinfo (or platform.processor())."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    try:
        sys.exit(main(ARGS))
    except nb.MeshError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
