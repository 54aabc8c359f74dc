#!/usr/bin/python3
"""Apparent E and nu of the plain RBSN lattice against the shear ratio alpha (uniaxial
stress, 1000-grain box, frictionless platens, gauge in the middle half).  Uses the
quasi-static driver of unittest/python/test_rbsn.py.  Environment as for the tests
(LDEM_LMP, LDEM_VORONOI, PYTHONPATH, LD_LIBRARY_PATH); not a test.
"""
import pathlib
import sys
import tempfile

here = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(here.parent.parent / "unittest" / "python"))
import test_rbsn  # noqa: E402
from ldemtest import run_voronoi  # noqa: E402

work = pathlib.Path(tempfile.mkdtemp(prefix="ldem_alpha_"))
run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 11, "-o", "box.data"], work)
E = 50e9
print("| alpha | E_app / E_R | nu | affine estimate (1-a)/(4+a) |")
print("|---|---|---|---|")
for alpha in (1.0, 0.8, 0.6, 0.4, 0.2):
    Eapp, nu, _ = test_rbsn.run_uniaxial(work, work / "box.data", E, alpha, steps=40000)
    print(f"| {alpha:.1f} | {Eapp / E:.4f} | {nu:.4f} | {(1 - alpha) / (4 + alpha):.4f} |", flush=True)
