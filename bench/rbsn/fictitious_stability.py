#!/usr/bin/python3
"""Stability of fix fictitious-stress (symmetric form) at the estimated time step, undamped
and with Cundall's local damping 0.3, for Asan gneiss, E2/E1 = 10 and 30 and nu12 at 0.98
of its limit, with E_R from a quarter of the largest longitudinal modulus of C to the
largest modulus: 1000-grain box, random velocities and spins, N steps at c x the estimate
of compute grain/timestep.  Undamped: the drift and fluctuation of the total energy
(kinetic + rotational + lattice + fictitious); damped: the energy at the end over that at
the start.  "unstable": the run stopped (fix nve/grain) or the energy grew 10x.
Environment as for the tests; not a test (doc/fictitious_stress.md 7).
Usage: fictitious_stability.py [--steps 10000] [--factor 0.9] [--form symmetric]
"""
import argparse
import pathlib
import sys
import tempfile
import time

import numpy as np

here = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(here.parent.parent / "unittest" / "python"))
from ldemtest import run_voronoi  # noqa: E402
from test_fictitious_energy import check_result, drift, energy_run  # noqa: E402


def limit(E1, E2, nu23):
    return np.sqrt((1 - nu23) * E1 / (2 * E2))


MATERIALS = {
    "Asan gneiss": dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3),
    "E2/E1 = 10": dict(E1=10e9, E2=100e9, G12=8e9, nu12=0.1, nu23=0.3),
    "E2/E1 = 30": dict(E1=5e9, E2=150e9, G12=5e9, nu12=0.05, nu23=0.3),
    "nu12 = 0.98 limit": dict(E1=54.4e9, E2=68.3e9, G12=17.1e9,
                              nu12=0.98 * limit(54.4e9, 68.3e9, 0.3), nu23=0.3),
}


def moduli(m):
    """(largest longitudinal modulus, smallest eigenvalue) of C, as the fix computes them."""
    S = np.zeros((6, 6))
    G23 = m["E2"] / (2 * (1 + m["nu23"]))
    S[0, 0], S[1, 1], S[2, 2] = 1 / m["E1"], 1 / m["E2"], 1 / m["E2"]
    S[0, 1] = S[1, 0] = S[0, 2] = S[2, 0] = -m["nu12"] / m["E1"]
    S[1, 2] = S[2, 1] = -m["nu23"] / m["E2"]
    S[3, 3], S[4, 4], S[5, 5] = 1 / G23, 1 / m["G12"], 1 / m["G12"]
    C = np.linalg.inv(S)
    Mk = C.copy()
    Mk[:3, 3:] *= np.sqrt(2)
    Mk[3:, :3] *= np.sqrt(2)
    Mk[3:, 3:] *= 2
    lmin = np.linalg.eigvalsh(Mk)[0]
    phi = np.linspace(0, np.pi / 2, 181)
    c, s = np.cos(phi), np.sin(phi)
    Mmax = np.max(C[0, 0] * c**4 + C[1, 1] * s**4 + 2 * (C[0, 1] + 2 * C[4, 4]) * s**2 * c**2)
    return Mmax, lmin


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--factor", type=float, default=0.9)
    ap.add_argument("--form", default="symmetric")
    ap.add_argument("--extra", default="", help="more fix keywords, e.g. 'slivers yes'")
    a = ap.parse_args()
    work = pathlib.Path(tempfile.mkdtemp(prefix="ldem_fstab_"))
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 5, "--quiet",
                 "-o", "box.data"], work)
    print(f"1000 grains, {a.steps} steps at {a.factor} of the estimate, force {a.form} {a.extra}")
    print("| material | E_R (GPa) | E_R / lambda_min | stiffness check: lowest / highest | "
          "undamped: drift / fluctuation | damped 0.3: E end / start | wall (s) |")
    print("|---|---|---|---|---|---|---|")
    for name, m in MATERIALS.items():
        Mmax, lmin = moduli(m)
        Emax = max(m["E1"], m["E2"])
        for E_R in sorted({0.25 * Mmax, lmin, 2 * lmin, 0.5 * (m["E1"] + m["E2"]), Emax}):
            t0 = time.time()
            cells = []
            verdict = ""
            for damp in (0.0, 0.3):
                # check warn: the check's verdict in the log, and the run goes on to show
                # what the dynamics do
                res, rows = energy_run(work, work / "box.data", m, E_R, a.form, a.steps,
                                       a.factor, damp=damp, every=100,
                                       extra=("check warn " if a.form == "symmetric" else "")
                                       + a.extra)
                ck = check_result(res.output)
                if ck and not verdict:
                    verdict = f"{ck[0]:.2g} ({'indefinite' if ck[0] < -1e-5 else 'no negative'})"
                ok = (res.returncode == 0 and len(rows) > 3 and np.all(np.isfinite(rows))
                      and rows[:, 4].max() < 10 * rows[0, 4])
                if not ok:
                    cells.append("unstable")
                elif damp == 0.0:
                    dr, fl = drift(rows, a.steps)
                    cells.append(f"{dr:.1e} / {fl:.1e}")
                else:
                    cells.append(f"{rows[-1, 4] / rows[0, 4]:.2e}")
            print(f"| {name} | {E_R / 1e9:.2f} | {E_R / lmin:.2f} | {verdict} | {cells[0]} | "
                  f"{cells[1]} | {time.time() - t0:.0f} |", flush=True)
