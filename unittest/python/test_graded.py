"""Graded specimens (ldem-voronoi --grade): the tool grades the grains towards a point, and
the lattice on graded grains still passes the patch test of test_fictitious.py.

The geometry of the grading (seed density, weighted Lloyd, volumes, facets) is tested in
unittest/test_voronoi.cpp; here the whole chain: command line -> data file -> LAMMPS.
"""
import subprocess

import numpy as np
import pytest

from ldemtest import VORONOI, Grains, expm_skew, run_voronoi
from test_fictitious import PL, fix_line, impose, open_lammps, ti_stiffness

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
    N_ = grains.nuclei()
    interior = set(grains.ids[grains.interior()])
    rng = np.random.default_rng(8)
    faces = {g: [(grains.facet(grains.index[g], fi), h) for fi, (_, h, _) in
                 enumerate(grains.faces[grains.index[g]])] for g in interior}
    for E_R, deg in ((PL["E1"], 30), (PL["E2"], 90)):
        th = np.radians(deg)
        axis = np.array([np.sin(th), 0.0, np.cos(th)])
        lmp = open_lammps(tmp_path, path, E_R, fix_line(PL, axis, f"force {force}"))
        Cm = ti_stiffness(**PL, a=axis)
        G = rng.uniform(-1e-3, 1e-3, (3, 3))
        eps, W = 0.5 * (G + G.T), 0.5 * (G - G.T)
        Q = expm_skew(W)
        impose(lmp, grains, N_, Q @ (np.eye(3) + eps), Q)
        lmp.command("run 0 post no")
        n = lmp.extract_global("nlocal")
        ids = lmp.numpy.extract_atom("id")[:n]
        f = lmp.numpy.extract_atom("f")[:n]
        t = lmp.numpy.extract_atom("torque")[:n]
        s = lmp.numpy.extract_compute("gs", 1, 2)[:n]
        sig = np.einsum("ijkl,kl->ij", Cm, eps)
        stress = max(np.abs(sig).max(), E_R * np.abs(eps).max())
        worst_f = worst_t = worst_s = 0.0
        checked = 0
        for k in range(n):
            g = int(ids[k])
            if g not in interior:
                continue
            checked += 1
            V = grains.volume[grains.index[g]]
            fbond, size = stress * V ** (2 / 3), V ** (1 / 3)
            worst_f = max(worst_f, np.linalg.norm(f[k]) / fbond)
            want = sig.copy()
            torque = np.zeros(3)
            for (area, _, nrm), h in faces[g]:
                want += area * h / (2 * V) * 0.5 * (np.outer(sig @ nrm, eps @ nrm) +
                                                     np.outer(eps @ nrm, sig @ nrm))
                torque += 0.5 * h * area * np.cross(eps @ nrm, sig @ nrm)
            worst_t = max(worst_t, np.linalg.norm(t[k] - Q @ torque) / (fbond * size))
            sv = s[k]
            S = np.array([[sv[0], sv[3], sv[4]], [sv[3], sv[1], sv[5]], [sv[4], sv[5], sv[2]]])
            worst_s = max(worst_s, np.abs(Q.T @ S @ Q - want).max())
        lmp.close()
        print(f"{force} E_R {E_R:.3g} {deg} deg: {checked} interior grains, max |f| / f_bond "
              f"{worst_f:.2e}, torque {worst_t:.2e}, stress error {worst_s / np.abs(sig).max():.2e}")
        assert checked > 500
        assert worst_f < 1e-10, (E_R, deg, worst_f)
        assert worst_t < 1e-10, (E_R, deg, worst_t)
        assert worst_s < 1e-10 * np.abs(sig).max(), (E_R, deg, worst_s / np.abs(sig).max())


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
