#!/usr/bin/python3
"""LDEM demo (`tools/ldem demo`): one unconfined compression test of Asan gneiss.

ldem-voronoi writes the 54 x 135 mm cylinder of about 1000 Voronoi grains with the cleavage
normal at --beta degrees from the load axis; LAMMPS (2 MPI ranks) runs in.asan_ucs (Table 1
values, no calibration) to 80 % of the peak after the peak.  Printed: the apparent modulus
(secant 20-50 % of the peak, gauge strain) beside the TI value, the UCS beside the strength
of the cleavage plane in Jaeger's theory, 2 c / ((1 - tan(phi) cot(beta)) sin(2 beta)) (which
controls at beta = 30 for any intact strength above it), the broken-bond and grain-split
counts and the wall time.  All angles: examples/asan_ucs/run_ucs.py.
"""
import argparse
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import run_ucs  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
ap.add_argument("--np", type=int, default=2)
ap.add_argument("--beta", type=float, default=30.0,
                help="angle (deg) between the load axis z and the cleavage-plane normal")
args = ap.parse_args()
sys.argv = [sys.argv[0], "--build", args.build, "--np", str(args.np), "--jobs", str(args.np),
            "--beta", f"{args.beta:g}"]
r = run_ucs.main()[0]
print()
print(f"RESULT beta {r['beta']:g} deg: E = {r['E'] / 1e9:.2f} GPa (TI theory "
      f"{r['E_theory'] / 1e9:.2f}, error {100 * (r['E'] / r['E_theory'] - 1):+.2f} %), "
      f"UCS = {r['UCS'] / 1e6:.1f} MPa (Jaeger's cleavage plane "
      f"{run_ucs.ucs_jaeger(r['beta'], 1e30) / 1e6:.1f}), grains split {r['split_tension']} in "
      f"tension + {r['split_shear']} in shear, broken bonds {r['broken_tension']} "
      f"tension + {r['broken_shear']} shear, {r['steps']} steps in {r['wall_s']:.1f} s on "
      f"{r['nprocs']} ranks")
