#!/usr/bin/env python3
"""Analytic beam/rod frequencies of the 1.0 x 0.1 x 0.1 m steel block, for comparison with 3D FE.

Cantilever (clamped at x = 0, free at x = 1) and, as a bonus, free-free:
  * Euler-Bernoulli bending: roots of 1 + cos(bL) cosh(bL) = 0 (clamped-free) and
    1 - cos(bL) cosh(bL) = 0 (free-free), f = (bL)^2 / (2 pi L^2) sqrt(EI / (rho A)).
  * Timoshenko bending (shear + rotary inertia), Cowper's shear coefficient for a rectangle
    kappa = 10 (1 + nu) / (12 + 11 nu); the 4x4 boundary-condition determinant of the exact
    Timoshenko solution is solved numerically (bracketing + Brent), no fitted formula.
  * Saint-Venant torsion, J from the exact series for a square, f_k = (2k-1)/(4L) sqrt(GJ/(rho I_p))
    (clamped-free), f_k = k/(2L) sqrt(GJ/(rho I_p)) (free-free).
  * Axial rod: f_k = (2k-1)/(4L) sqrt(E/rho) (clamped-free), f_k = k/(2L) sqrt(E/rho) (free-free).

The y and z bending frequencies are equal (square section). With --ngsolve JSON (default:
tests/reference/ngsolve_block_tet10.json, if present) a comparison table against the NGSolve 3D
result is printed; FE modes are matched by their kind (classified in that JSON).

Usage:
    .venv/bin/python tests/reference/beam_theory.py -o tests/reference/beam_theory_block.json
"""
import argparse
import json
import math
import os
import sys

import numpy as np
from scipy.optimize import brentq

L, A_SIDE = 1.0, 0.1
MATERIAL = {"E_pa": 2.1e11, "nu": 0.3, "rho_kg_m3": 7850.0}


def section(a=A_SIDE):
    """Square section properties: area (m^2), second moment I (m^4), polar I_p (m^4),
    Saint-Venant torsion constant J (m^4, exact series) and J / a^4."""
    area, inertia, polar = a * a, a**4 / 12, a**4 / 6
    s = sum(math.tanh(n * math.pi / 2) / n**5 for n in range(1, 200, 2))
    j_coef = (1 - 192 / math.pi**5 * s) / 3
    return {"A_m2": area, "I_m4": inertia, "Ip_m4": polar, "J_m4": j_coef * a**4, "J_over_a4": j_coef}


def cowper_kappa(nu):
    """Cowper's shear coefficient of a rectangular section (dimensionless)."""
    return 10 * (1 + nu) / (12 + 11 * nu)


def euler_bernoulli_roots(n, bc):
    """First n roots bL of the Euler-Bernoulli frequency equation (bc "clamped-free" / "free-free")."""
    sign = 1.0 if bc == "clamped-free" else -1.0
    g = lambda b: 1 + sign * math.cos(b) * math.cosh(b)  # noqa: E731
    g_scaled = lambda b: g(b) / math.cosh(b)  # noqa: E731  same roots, bounded
    roots, b = [], 1e-3
    while len(roots) < n:
        if g_scaled(b) * g_scaled(b + 0.01) < 0:
            roots.append(brentq(g_scaled, b, b + 0.01, xtol=1e-15))
        b += 0.01
    return roots


class Timoshenko:
    """Exact Timoshenko beam solution basis at frequency omega (rad/s), below the cutoff.

    w = C1 cosh(al x) + C2 sinh(al x) + C3 cos(be x) + C4 sin(be x), rotation psi from
    kGA (w'' - psi') + rho A om^2 w = 0; al^2 and -be^2 are the roots of
    kGA EI s^4 + om^2 (kGA rho I + EI rho A) s^2 + rho A om^2 (rho I om^2 - kGA) = 0.
    """

    def __init__(self, E, G, rho, area, inertia, kappa):
        self.EI, self.kGA, self.rA, self.rI = E * inertia, kappa * G * area, rho * area, rho * inertia
        self.omega_cutoff = math.sqrt(self.kGA / self.rI)

    def rows(self, omega, x):
        """Rows [w, psi, EI psi', kGA (w' - psi)] of the basis (4 x 4) at x."""
        if not 0 < omega < self.omega_cutoff:
            raise ValueError("omega outside (0, cutoff)")
        a2 = self.kGA * self.EI
        b1 = omega**2 * (self.kGA * self.rI + self.EI * self.rA)
        c0 = self.rA * omega**2 * (self.rI * omega**2 - self.kGA)
        disc = math.sqrt(b1 * b1 - 4 * a2 * c0)
        al = math.sqrt((-b1 + disc) / (2 * a2))
        be = math.sqrt((b1 + disc) / (2 * a2))
        q = self.rA * omega**2 / self.kGA
        ra = al + q / al  # cosh -> ra sinh, sinh -> ra cosh
        qb = q / be - be  # cos -> qb sin, sin -> -qb cos
        ch, sh, c, s = math.cosh(al * x), math.sinh(al * x), math.cos(be * x), math.sin(be * x)
        w = [ch, sh, c, s]
        dw = [al * sh, al * ch, -be * s, be * c]
        psi = [ra * sh, ra * ch, qb * s, -qb * c]
        dpsi = [ra * al * ch, ra * al * sh, qb * be * c, qb * be * s]
        shear = [self.kGA * (dw[i] - psi[i]) for i in range(4)]
        return np.array([w, psi, [self.EI * d for d in dpsi], shear])

    def det(self, omega, bc, length):
        """Boundary-condition determinant (scaled by cosh(al L)) for bc "clamped-free" / "free-free"."""
        r0, r1 = self.rows(omega, 0.0), self.rows(omega, length)
        left = r0[[0, 1]] if bc == "clamped-free" else r0[[2, 3]]
        m = np.vstack([left, r1[[2, 3]]])
        m = m / np.max(np.abs(m), axis=1, keepdims=True)  # row scaling, does not move roots
        return np.linalg.det(m)

    def frequencies(self, n, bc, length, f_max_hz=None):
        """First n natural frequencies (Hz), bracketed on a fine log grid and refined by Brent."""
        om_hi = self.omega_cutoff * 0.999 if f_max_hz is None else 2 * math.pi * f_max_hz
        grid = np.geomspace(2 * math.pi * 1.0, om_hi, 20000)
        vals = [self.det(o, bc, length) for o in grid]
        out = []
        for i in range(len(grid) - 1):
            if vals[i] == 0 or vals[i] * vals[i + 1] < 0:
                o = brentq(lambda om: self.det(om, bc, length), grid[i], grid[i + 1], xtol=1e-12, rtol=1e-15)
                # guard against a sign change that is not a root (a jump): the root must be tiny
                if abs(self.det(o, bc, length)) <= 1e-4 * max(abs(vals[i]), abs(vals[i + 1])):
                    out.append(o / (2 * math.pi))
            if len(out) == n:
                break
        if len(out) < n:
            raise RuntimeError(f"only {len(out)} Timoshenko roots found below the cutoff")
        return out


def beam_results(material=MATERIAL, length=L, a=A_SIDE):
    """All analytic frequencies (Hz) with formula names and assumptions, JSON-ready."""
    E, nu, rho = material["E_pa"], material["nu"], material["rho_kg_m3"]
    G = E / (2 * (1 + nu))
    sec = section(a)
    kappa = cowper_kappa(nu)
    c_b = math.sqrt(E * sec["I_m4"] / (rho * sec["A_m2"])) / length**2 / (2 * math.pi)
    c_t = math.sqrt(G * sec["J_m4"] / (rho * sec["Ip_m4"]))
    c_a = math.sqrt(E / rho)
    tim = Timoshenko(E, G, rho, sec["A_m2"], sec["I_m4"], kappa)
    def scaled(factor):
        """Timoshenko beam with shear stiffness x factor and rotary inertia / factor."""
        t = Timoshenko(E, G * factor, rho, sec["A_m2"], sec["I_m4"], kappa)
        t.rI /= factor
        t.omega_cutoff = math.sqrt(t.kGA / t.rI)
        return t

    res = {"cases": {}}
    for bc in ("clamped-free", "free-free"):
        roots = euler_bernoulli_roots(2, bc)
        eb = [r * r * c_b for r in roots]
        tb = tim.frequencies(2, bc, length)
        # Self-check: scaling shear stiffness up and rotary inertia down by s, Timoshenko must
        # converge to Euler-Bernoulli like 1/s (deviation < 2e-5 at s = 1e4, ratio 10 from 1e3).
        dev = {f: [x / y - 1 for x, y in zip(scaled(f).frequencies(2, bc, length, 2 * eb[1]), eb)] for f in (1e3, 1e4)}
        check = max(abs(d) for d in dev[1e4])
        ratios = [a / b for a, b in zip(dev[1e3], dev[1e4])]
        if check > 2e-5 or any(abs(r - 10) > 0.1 for r in ratios):
            raise RuntimeError(f"Timoshenko -> Euler-Bernoulli limit check failed ({bc}): deviations {dev}")
        k = (1, 2)
        if bc == "clamped-free":
            tors = [(2 * i - 1) / (4 * length) * c_t for i in k]
            axial = [(2 * i - 1) / (4 * length) * c_a for i in k]
            t_formula, a_formula = "f_k = (2k-1)/(4L) sqrt(G J/(rho I_p))", "f_k = (2k-1)/(4L) sqrt(E/rho)"
            eb_formula = "1 + cos(bL) cosh(bL) = 0, f = (bL)^2/(2 pi L^2) sqrt(EI/(rho A))"
        else:
            tors = [i / (2 * length) * c_t for i in k]
            axial = [i / (2 * length) * c_a for i in k]
            t_formula, a_formula = "f_k = k/(2L) sqrt(G J/(rho I_p))", "f_k = k/(2L) sqrt(E/rho)"
            eb_formula = "1 - cos(bL) cosh(bL) = 0, f = (bL)^2/(2 pi L^2) sqrt(EI/(rho A))"
        res["cases"][bc] = {
            "bending_euler_bernoulli_hz": {"values": eb, "bL": roots, "formula": eb_formula,
                                           "note": "each value is a y/z pair (square section)"},
            "bending_timoshenko_hz": {"values": tb, "formula": "exact Timoshenko solution, 4x4 BC determinant = 0 "
                                      "(Brent), shear coefficient Cowper", "note": "each value is a y/z pair",
                                      "euler_bernoulli_limit_rel_check": check},
            "torsion_saint_venant_hz": {"values": tors, "formula": t_formula},
            "axial_rod_hz": {"values": axial, "formula": a_formula},
        }
    res.update({
        "geometry": {"L_m": length, "a_m": a, "section": "square a x a"},
        "material": material,
        "derived": {"G_pa": G, "kappa_cowper": kappa, **sec, "omega_cutoff_timoshenko_rad_s": tim.omega_cutoff},
        "assumptions": [
            "Clamp: Timoshenko w = psi = 0 at x = 0; Saint-Venant torsion with free warping; rod with free "
            "lateral contraction. The 3D clamp (every DOF of the x = 0 face fixed) also restrains warping and "
            "Poisson contraction at the root, so converged 3D FE frequencies are expected a few 0.1 % ABOVE "
            "Timoshenko bending, Saint-Venant torsion and the rod value (cantilever); coarse FE (tet4) are higher "
            "still (too stiff).",
            "Free-free: no clamp effect; remaining model differences are 3D effects (section warping, "
            "lateral inertia of the rod: Rayleigh-Love lowers the axial value slightly), and FE discretisation "
            "error is upward.",
            "Euler-Bernoulli ignores shear and rotary inertia: it is ABOVE Timoshenko, for this L/a = 10 block by "
            + ", ".join(
                f"{bc} mode {i + 1}: {100 * (c['bending_euler_bernoulli_hz']['values'][i] / c['bending_timoshenko_hz']['values'][i] - 1):.2f} %"
                for bc, c in res["cases"].items() for i in range(2)
            ) + ".",
        ],
        "command": ".venv/bin/python tests/reference/beam_theory.py -o tests/reference/beam_theory_block.json",
    })
    return res


def fe_by_kind(freqs, kinds):
    """FE frequencies grouped: bending (y and z together, ascending), torsion, axial."""
    out = {"bending": [], "torsion": [], "axial": []}
    for f, k in zip(freqs, kinds):
        key = "bending" if k.startswith("bending") else k
        if key in out:
            out[key].append(f)
    return out


def comparison_rows(res, fe):
    """Table rows (case, mode, beam model, beam Hz, FE Hz, FE/beam - 1)."""
    rows = []
    for bc, fe_key in (("clamped-free", "clamped"), ("free-free", "free_free")):
        c = res["cases"][bc]
        groups = fe_by_kind(fe[f"{fe_key}_hz"], fe[f"{fe_key}_kind"])
        for i in range(2):
            pair = groups["bending"][2 * i: 2 * i + 2]
            for model, key in (("Euler-Bernoulli", "bending_euler_bernoulli_hz"), ("Timoshenko", "bending_timoshenko_hz")):
                b = c[key]["values"][i]
                for fv in pair:
                    rows.append((bc, f"bending {i + 1}", model, b, fv, fv / b - 1))
        for kind, key, model in (("torsion", "torsion_saint_venant_hz", "Saint-Venant"), ("axial", "axial_rod_hz", "rod")):
            for i, fv in enumerate(groups[kind][:2]):
                b = c[key]["values"][i]
                rows.append((bc, f"{kind} {i + 1}", model, b, fv, fv / b - 1))
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, help="output JSON path")
    here = os.path.dirname(os.path.abspath(__file__))
    p.add_argument("--ngsolve", default=os.path.join(here, "ngsolve_block_tet10.json"),
                   help="NGSolve reference JSON to compare with (skipped if absent)")
    a = p.parse_args(argv)
    res = beam_results()
    if os.path.isfile(a.ngsolve):
        with open(a.ngsolve) as f:
            fe = json.load(f)
        rows = comparison_rows(res, fe)
        res["comparison"] = {
            "fe_reference": os.path.relpath(a.ngsolve, os.getcwd()),
            "fe_mesh_sha256": fe.get("mesh_sha256"),
            "rows": [dict(zip(("case", "mode", "beam_model", "beam_hz", "fe_hz", "fe_over_beam_minus_1"), r))
                     for r in rows],
        }
        print(f"beam theory vs NGSolve order {fe['order']} ({fe['mesh']}, {fe['ndof']} DOF)")
        print(f"{'case':<13} {'mode':<10} {'beam model':<16} {'beam Hz':>11} {'FE Hz':>11} {'FE/beam-1':>10}")
        for r in rows:
            print(f"{r[0]:<13} {r[1]:<10} {r[2]:<16} {r[3]:11.3f} {r[4]:11.3f} {100 * r[5]:+9.3f}%")
    else:
        print(f"(no NGSolve JSON at {a.ngsolve}: comparison skipped)")
        for bc, c in res["cases"].items():
            for k, v in c.items():
                print(bc, k, [round(x, 4) for x in v["values"]])
    with open(a.output, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(f"-> {a.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
