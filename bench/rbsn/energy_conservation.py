#!/usr/bin/python3
"""Energy conservation of fix fictitious-stress in undamped explicit dynamics
(doc/fictitious_stress.md 2, doc/stability.md): a Voronoi box, random velocities and spins,
no damping, N steps at a fraction of the estimated critical step.  Prints, per form and
material, the drift of the total energy ke + rotational ke + ebond + fictitious energy
(change of its fitted linear trend over the run, relative to its mean, after the first
tenth of the run), its fluctuation, and the largest total energy over the initial one.
Environment as for the tests; not a test.
Usage: energy_conservation.py [--steps N] [--factor F] [--grains N] [--forms f ...]
       [--np P] [--cases name ...]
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

from test_fictitious_energy import drift, energy_run  # noqa: E402

MATERIALS = {
    "asan": (dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3), 61.35e9),
    "e2e1_10": (dict(E1=10e9, E2=100e9, G12=5e9, nu12=0.1, nu23=0.3), 55e9),
    "e2e1_30": (dict(E1=5e9, E2=150e9, G12=4e9, nu12=0.03, nu23=0.3), 77.5e9),
}


def run(work, data, mat, E_R, form, steps, factor, nprocs=1):
    t0 = time.time()
    # check warn: an indefinite stiffness is reported, and the run goes on to show it
    res, rows = energy_run(work, data, mat, E_R, form, steps, factor, nprocs,
                           extra="check warn" if form == "symmetric" else "")
    return res, rows, time.time() - t0


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--factor", type=float, default=0.5)
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--forms", nargs="+", default=["symmetric", "average"])
    ap.add_argument("--cases", nargs="+", default=["asan", "e2e1_10"])
    ap.add_argument("--er", type=float, nargs="+", help="E_R values (GPa) instead of the default")
    a = ap.parse_args()
    work = pathlib.Path(tempfile.mkdtemp(prefix="ldem_energy_"))
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", a.grains, "--seed", 5, "--quiet",
                 "-o", "box.data"], work)
    print(f"{a.grains} grains, {a.steps} steps at {a.factor} of the estimate, {a.np} rank(s)")
    print("| material | E_R (GPa) | form | energy drift | fluctuation | max E / E(0) | wall (s) |")
    print("|---|---|---|---|---|---|---|")
    for case in a.cases:
        mat, E_R0 = MATERIALS[case]
        for E_R, form in [(e, f) for e in ([v * 1e9 for v in a.er] if a.er else [E_R0])
                          for f in a.forms]:
            res, rows, wall = run(work, work / "box.data", mat, E_R, form, a.steps, a.factor, a.np)
            if res.returncode != 0 or len(rows) < 3:
                print(f"| {case} | {E_R / 1e9:g} | {form} | failed | | | {wall:.1f} |", flush=True)
                continue
            dr, fl = drift(rows, a.steps)
            print(f"| {case} | {E_R / 1e9:g} | {form} | {dr:.2e} | {fl:.2e} | "
                  f"{np.nanmax(rows[:, 4]) / rows[0, 4]:.4g} | {wall:.1f} |", flush=True)
