"""examples/asan_ucs/in.asan_ucs: unconfined compression of Asan gneiss (the fracture issue).

The driver runs beta = 0, 15, ..., 90 (1000 grains, one rank each, two side by side), with
grains that split along their cleavage plane (fix cleavage-split, Table 1 strengths; not
within 15 mm of the ends), between rigid platens that move axially and may translate
sideways.  Asserted: the apparent modulus within 1 % of the TI formula at every angle; no
shear force between the platens; along and across the cleavage plane
(beta = 0, 90) the peak is that of the bonds, close to (and not above) their Mohr-Coulomb
strength 2 c cos(phi) / (1 - sin(phi)) = 177 MPa, and no grain splits before it; at every
angle the strength follows Jaeger's plane-of-weakness curve (intact strength C0 = the
model's mean at 0 and 90) within 10 %, lowest between 30 and 60 degrees, where grains
split in shear; no split within the margin of the ends; no grain faster than 10x the
platen speed before the first rupture, and after it not faster than the elastic rebound
allows, none outside the specimen; bonds broken in both modes; 1 vs 2 ranks at 45 degrees
(with splits): peak within 3 %.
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
        assert r["E"] == pytest.approx(run_ucs.E_theory(beta), rel=0.01), beta


def test_along_and_across_the_plane_the_peak_is_the_bond_strength(sweep):
    for beta, r in sweep.items():
        assert r["UCS"] < 1.01 * run_ucs.C0_BOND, beta
        assert r["broken_tension"] > 0 and r["broken_shear"] > 0
    # the plane cannot slip: the bonds decide, within 10 % of their bound, and no grain
    # splits before the peak (a few split after it, as the specimen comes apart)
    for beta in (0, 90):
        assert sweep[beta]["UCS"] > 0.9 * run_ucs.C0_BOND, beta
        assert sweep[beta]["splits_to_peak"] == 0, beta


def test_strength_follows_the_plane_of_weakness(sweep):
    C0 = 0.5 * (sweep[0]["UCS"] + sweep[90]["UCS"])
    for beta, r in sweep.items():
        assert r["UCS"] == pytest.approx(run_ucs.ucs_jaeger(beta, C0), rel=0.10), beta
    for beta in (30, 45, 60):
        assert sweep[beta]["split_shear"] > 10, beta
        assert sweep[beta]["splits_to_peak"] > 0, beta     # the plane decides the peak
    # the U shape: the weakest orientation lies between 30 and 60 degrees, well below C0
    # (without splitting the model gives 0.96 C0 at 45 degrees, mean of 3 seeds)
    weakest = min(sweep, key=lambda b: sweep[b]["UCS"])
    assert 30 <= weakest <= 60
    assert sweep[45]["UCS"] < 0.75 * C0


def test_no_split_next_to_the_platens(sweep):
    """split_margin (15 mm): no parent centroid within it of either end (z = +-67.5 mm;
    the grains move by less than 0.3 mm before the run stops)."""
    for beta, r in sweep.items():
        assert r["split_zmax"] < 0.0675 - 0.015 + 0.0005, beta


def test_the_platens_carry_no_shear_force(sweep):
    """The platens slide sideways: over the elastic part of the loading the shear force
    between them is under 0.1 % of the axial force (median; with platens fixed sideways
    it is 1.3 % at 45 degrees on 300 grains)."""
    for beta, r in sweep.items():
        assert r["platen_shear"] < 1e-3, beta


def test_no_grain_escapes(sweep):
    """Until the first bond breaks every grain moves slower than 10x the platen speed (the
    example loads at 4x until then, -var vfast 4, and the grains follow at 3.9x).  A
    rupture releases its elastic energy dynamically: the grains near it then reach the
    rebound velocity sigma / (rho c) of the released stress (about 14 m/s at 170 MPa);
    none moves faster than twice that of the peak stress, and none leaves the specimen
    (centroid more than one grain size outside it) during the run."""
    for beta, r in sweep.items():
        assert r["vmax_prerupture"] < 10 * VPLATEN, beta
        assert r["vmax"] < 2 * run_ucs.rebound_velocity(r["UCS"], beta), beta
        assert r["escaped"] == 0, beta


def test_fast_elastic_loading_leaves_the_peak(sweep, tmp_path):
    """The example loads at 4x the platen speed until the first bond breaks or grain splits
    (-var vfast 4),
    then at the platen speed: the same peak and modulus as loading at one speed throughout
    (seed 1, 45 degrees: 112.27 against 112.26 MPa, E 47.41 against 47.43 GPa).  Loading the
    whole run at 4x raises the peak by 1.5 %."""
    one = drive(tmp_path, "--beta", 45, "--var", "vfast", "1")
    assert one[45]["UCS"] == pytest.approx(sweep[45]["UCS"], rel=0.005)
    assert one[45]["E"] == pytest.approx(sweep[45]["E"], rel=0.005)
    # the fast part is shorter: the run takes fewer steps
    assert sweep[45]["steps"] < 0.6 * one[45]["steps"]


def test_one_vs_two_ranks(sweep, tmp_path):
    two = drive(tmp_path, "--beta", 45, "--np", 2, "--jobs", 2)
    assert two[45]["UCS"] == pytest.approx(sweep[45]["UCS"], rel=0.03)
    assert two[45]["E"] == pytest.approx(sweep[45]["E"], rel=0.005)
    assert two[45]["split_shear"] > 10
    # every grain is still there: the atom count is the initial one plus the splits
    assert two[45]["grains_end"] == 1000 + two[45]["split_tension"] + two[45]["split_shear"]


@pytest.mark.parametrize("vfast", ["0", "0.5"])
def test_bad_vfast_stops_with_a_message(tmp_path, vfast):
    """-var vfast below 1 would load the elastic part slower than the rest, and 0 would
    divide by zero at the switch: the script stops before reading any data."""
    env = dict(os.environ, LD_LIBRARY_PATH=BUILD)
    proc = subprocess.run([os.path.join(BUILD, "lmp"), "-in", os.path.join(ROOT, "examples",
                           "asan_ucs", "in.asan_ucs"), "-var", "vfast", vfast, "-log", "none"],
                          cwd=tmp_path, capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode != 0
    assert "vfast must be at least 1" in proc.stdout and f"not {vfast}" in proc.stdout


def test_symmetric_form_with_slivers_keeps_the_strength(tmp_path):
    """Fracture with the energy-conserving form (beta = 0, no splitting, E_R = 34 GPa, at
    most the smallest eigenvalue of C as that form needs).  Without slivers a cracked
    grain's slivers (between its nucleus and the crack face) keep only C - E_R I, and the
    peak falls 11 % below the averaged form's (152.8 against 172.4 MPa, 2026-12-21);
    'slivers yes' gives them the lattice's E_R back: 173.5 MPa, and the modulus within
    0.02 % of the TI value (54.00 GPa without, 54.41 with, 54.40 in theory; the slivers of
    the cylinder's free mantle)."""
    common = ("--beta", 0, "--jobs", 1, "--var", "split", 0, "--var", "E_R", "34e9")
    avg = drive(tmp_path / "average", *common)[0]
    sym = drive(tmp_path / "symmetric", *common, "--var", "fsform", "symmetric")[0]
    sl = drive(tmp_path / "slivers", *common, "--var", "fsform", "symmetric slivers yes")[0]
    print(f"UCS: average {avg['UCS'] / 1e6:.1f}, symmetric {sym['UCS'] / 1e6:.1f}, with "
          f"slivers {sl['UCS'] / 1e6:.1f} MPa; E with slivers {sl['E'] / 1e9:.2f} GPa")
    assert sym["UCS"] < 0.95 * avg["UCS"]
    assert sl["UCS"] == pytest.approx(avg["UCS"], rel=0.03)
    assert sl["E"] == pytest.approx(run_ucs.E_theory(0), rel=0.003)
