"""examples/asan_ucs/in.asan_ucs: unconfined compression of Asan gneiss (the fracture issue).

The driver runs beta = 0, 15, ..., 90 (1000 grains, one rank each, two side by side).
Asserted: the apparent modulus within 3 % of the TI formula at every angle; the peak of
the elastically uniform lattice close to (and not above) the bond Mohr-Coulomb strength
2 c cos(phi) / (1 - sin(phi)) = 177 MPa; no grain faster than 10x the platen speed before
the first rupture, and after it not faster than the elastic rebound allows, none outside
the specimen; bonds broken in both modes; 1 vs 2 ranks: peak within 2 %.
"""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.environ.get("LDEM_ROOT", os.path.join(os.path.dirname(__file__), "..", ".."))
DRIVER = os.path.join(ROOT, "examples", "asan_ucs", "run_ucs.py")
BUILD = os.environ.get("LDEM_BUILD", os.path.dirname(os.environ.get("LDEM_LMP", "")))
sys.path.insert(0, os.path.dirname(DRIVER))
import run_ucs  # noqa: E402

VPLATEN = 0.04


def drive(out, *args):
    proc = subprocess.run([sys.executable, DRIVER, "--build", BUILD, "--out", str(out),
                           "--no-plot", *map(str, args)], capture_output=True, text=True,
                          timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    print(proc.stdout)
    with open(os.path.join(out, "ucs_results.json")) as f:
        return {r["beta"]: r for r in json.load(f)["results"]}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    return drive(tmp_path_factory.mktemp("ucs"), "--jobs", 2)


def test_modulus_follows_the_TI_curve(sweep):
    assert sorted(sweep) == [0, 15, 30, 45, 60, 75, 90]
    for beta, r in sweep.items():
        assert r["E"] == pytest.approx(run_ucs.E_theory(beta), rel=0.03), beta


def test_peak_is_the_bond_strength_of_a_uniform_lattice(sweep):
    for beta, r in sweep.items():
        assert 0.7 * run_ucs.C0_BOND < r["UCS"] < 1.01 * run_ucs.C0_BOND, beta
        assert r["broken_tension"] > 0 and r["broken_shear"] > 0
    # along and across the plane the stress is the most uniform: within 10 % of the bound
    assert sweep[0]["UCS"] > 0.9 * run_ucs.C0_BOND
    assert sweep[90]["UCS"] > 0.9 * run_ucs.C0_BOND


def test_no_grain_escapes(sweep):
    """Until the first bond breaks every grain moves slower than 10x the platen speed.  A
    rupture releases its elastic energy dynamically: the grains near it then reach the
    rebound velocity sigma / (rho c) of the released stress (about 14 m/s at 170 MPa);
    none moves faster than twice that of the peak stress, and none leaves the specimen
    (centroid more than one grain size outside it) during the run."""
    for beta, r in sweep.items():
        assert r["vmax_prerupture"] < 10 * VPLATEN, beta
        assert r["vmax"] < 2 * run_ucs.rebound_velocity(r["UCS"], beta), beta
        assert r["escaped"] == 0, beta


def test_one_vs_two_ranks(sweep, tmp_path):
    two = drive(tmp_path, "--beta", 0, "--np", 2, "--jobs", 2)
    assert two[0]["UCS"] == pytest.approx(sweep[0]["UCS"], rel=0.02)
    assert two[0]["E"] == pytest.approx(sweep[0]["E"], rel=0.005)
