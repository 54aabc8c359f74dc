"""Graded specimens (ldem-voronoi --grade): the tool grades the grains towards a point, and
the lattice on graded grains still passes the patch test of test_fictitious.py.

The geometry of the grading (seed density, weighted Lloyd, volumes, facets) is tested in
unittest/test_voronoi.cpp; here the whole chain: command line -> data file -> LAMMPS.
"""
import subprocess

import numpy as np
import pytest

from ldemtest import VORONOI, Grains, run_voronoi
from test_fictitious import PL, affine_patch_errors

# a 50 mm cube graded towards the centre of its top face (a point load): s0 within
# 10 mm, growing by 1.25 per grain up to 3 s0; 1500 grains fix s0 (about 1.9 mm)
L, R0, RATIO, GROWTH, N = 0.05, 0.01, 3.0, 1.25, 1500
POINT = np.array([0.0, 0.0, L / 2])


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    d = tmp_path_factory.mktemp("graded")
    out = run_voronoi(["--box", L, L, L, "--grains", N, "--grade", *POINT, R0, RATIO, GROWTH,
                       "--seed", 4, "-o", "graded.data"], d)
    s0 = float(out.split("s0 = ")[1].split()[0])
    return d / "graded.data", s0


def test_graded_sizes(graded):
    """The data file is graded: mean grain volume ~ s0^3 within R0 and ~ (RATIO s0)^3
    beyond the transition, each to a factor 1.5 (the tolerance of test_voronoi.cpp:
    boundary grains of the zones and the scatter of ~100 grains)."""
    path, s0 = graded
    g = Grains(path)
    assert len(g.ids) == N
    assert abs(g.volume.sum() / L ** 3 - 1) < 1e-12
    r = np.linalg.norm(g.x - POINT, axis=1)
    r_cap = R0 + (RATIO - 1) * s0 / (GROWTH - 1)
    near, far = g.volume[r < R0], g.volume[r > r_cap + RATIO * s0]
    print(f"s0 {s0:.4g} m: {len(near)} grains within R0, mean volume {near.mean() / s0 ** 3:.3f} s0^3; "
          f"{len(far)} beyond r_cap, {far.mean() / (RATIO * s0) ** 3:.3f} (RATIO s0)^3")
    assert len(near) > 50 and len(far) > 50
    assert 1 / 1.5 < near.mean() / s0 ** 3 < 1.5
    assert 1 / 1.5 < far.mean() / (RATIO * s0) ** 3 < 1.5


@pytest.mark.parametrize("force", ["average", "compact", "lever"])
def test_patch_test_graded(graded, tmp_path, force):
    """test_fictitious.test_patch_test_ti on graded grains (three times smaller near the
    point than far from it): under an affine strain with a finite rotation the interior
    grains are in equilibrium to 1e-10 of a bond force and carry the Love-Weber stress
    C : eps (plus its predicted second-order terms) to 1e-10, here at two orientations of
    the isotropy plane and E_R = E1, E2.  The bond force and the size in the tolerances
    are each grain's own (sigma or E_R eps times V^(2/3), V^(1/3)): one scale for the
    whole specimen would be 9 times too loose on the finest grains."""
    path, s0 = graded
    grains = Grains(path)
    interior = set(grains.ids[grains.interior()])
    rng = np.random.default_rng(8)
    for E_R, deg in ((PL["E1"], 30), (PL["E2"], 90)):
        checked, ef, et, es = affine_patch_errors(tmp_path, path, grains, interior, E_R, deg,
                                                  force, rng, per_grain=True)
        print(f"{force} E_R {E_R:.3g} {deg} deg: {checked} interior grains, max |f| / f_bond "
              f"{ef:.2e}, torque {et:.2e}, stress error {es:.2e}")
        assert checked > 500
        assert ef < 1e-10, (E_R, deg, ef)
        assert et < 1e-10, (E_R, deg, et)
        assert es < 1e-10, (E_R, deg, es)


@pytest.mark.parametrize("args,message", [
    (["0", "0", "0.025", "0", "3"], "R0 must be positive"),
    (["0", "0", "0.025", "0.01", "0.5"], "RATIO must be at least 1"),
    (["0", "0", "0.025", "0.01", "3", "1"], "GROWTH must be greater than 1"),
    (["0", "0", "0.03", "0.01", "3"], "lies outside the specimen"),
    (["0", "0", "0.025", "0.01"], "is not a number"),
    (["0", "0", "0.025", "0.01", "3", "fast"], "unknown argument 'fast'"),
])
def test_bad_grade(tmp_path, args, message):
    proc = subprocess.run([VORONOI, "--box", str(L), str(L), str(L), "--grains", "100", "--grade",
                           *args, "-o", "x.data"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1
    assert message in proc.stderr, proc.stderr
    assert not (tmp_path / "x.data").exists()


def test_grade_needs_random_seeds(tmp_path):
    proc = subprocess.run([VORONOI, "--box", "0.05", "0.05", "0.05", "--lattice", "4", "4", "4",
                           "--grade", "0", "0", "0.025", "0.01", "3", "-o", "x.data"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert "--grade needs --grains or --grain-size" in proc.stderr, proc.stderr
