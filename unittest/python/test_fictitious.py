"""fix fictitious-stress: transversely isotropic elasticity on the RBSN lattice.

Patch test at several orientations and E_R; bad constants; parallel consistency.
The quasi-static virtual laboratory tests are in test_ti_lab.py.
"""
import os

import numpy as np
import pytest

import ldemtest
from ldemtest import READ_DATA, Grains, expm_skew, run_lammps, run_voronoi

HEAD = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
"""
# the paper's point-load material (GPa)
PL = dict(E1=30e9, E2=70e9, G12=20e9, nu12=0.2, nu23=0.3)


def ti_stiffness(E1, E2, G12, nu12, nu23, a):
    """4th-order TI stiffness about the unit normal a, by inverting the compliance."""
    S = np.zeros((6, 6))
    G23 = E2 / (2 * (1 + nu23))
    S[0, 0], S[1, 1], S[2, 2] = 1 / E1, 1 / E2, 1 / E2
    S[0, 1] = S[1, 0] = S[0, 2] = S[2, 0] = -nu12 / E1
    S[1, 2] = S[2, 1] = -nu23 / E2
    S[3, 3], S[4, 4], S[5, 5] = 1 / G23, 1 / G12, 1 / G12
    Cv = np.linalg.inv(S)    # Voigt 11 22 33 23 31 12 with engineering shear
    idx = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (1, 2): 3, (2, 1): 3, (0, 2): 4, (2, 0): 4,
           (0, 1): 5, (1, 0): 5}
    Cm = np.zeros((3, 3, 3, 3))
    for i in range(3):
        for j in range(3):
            for k in range(3):
                for l in range(3):
                    Cm[i, j, k, l] = Cv[idx[i, j], idx[k, l]]
    # material frame: e1 = a
    a = np.asarray(a, float) / np.linalg.norm(a)
    t = np.cross(a, [1, 0, 0] if abs(a[0]) < 0.9 else [0, 1, 0])
    t /= np.linalg.norm(t)
    Q = np.array([a, t, np.cross(a, t)]).T    # columns: material axes in the lab
    return np.einsum("ia,jb,kc,ld,abcd->ijkl", Q, Q, Q, Q, Cm)


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    d = tmp_path_factory.mktemp("box")
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 21, "-o", "box.data"], d)
    return d / "box.data"


def fix_line(mat, axis, extra=""):
    return (f"fix fs all fictitious-stress {mat['E1']} {mat['E2']} {mat['G12']} {mat['nu12']} "
            f"{mat['nu23']} axis {axis[0]} {axis[1]} {axis[2]} {extra}\n")


def open_lammps(workdir, data, E_R, fixcmd):
    return ldemtest.open_lammps(workdir, HEAD, data, f"""bond_style rbsn/aniso
bond_coeff * {E_R}
{fixcmd}
compute gs all grain-stress
fix 1 all nve/grain
run 0 post no
""")


def impose(lmp, grains, N, F, Q):
    ldemtest.impose(lmp, grains, F, Q, N)


def affine_patch_errors(tmp_path, data, grains, interior, E_R, deg, force, rng,
                        per_grain=False):
    """One affine strain with a finite rotation (isotropy plane at deg from z, in the x-z
    plane) on the specimen `data`: the largest force and torque on an interior grain and
    the largest error of its Love-Weber stress against C : eps plus the predicted
    second-order terms, relative to a typical bond force, that force times the grain size,
    and the largest stress.  The bond-force scale is the larger of the spring and the total
    facet stress times V^(2/3), with the mean grain volume, or each grain's own
    (per_grain: on a graded specimen one scale would be loose on the fine grains).
    Returns (interior grains checked, force, torque, stress errors)."""
    N = grains.nuclei()
    # facet geometry of the interior grains, computed once per specimen
    cache = grains.__dict__.setdefault("_patch_facets", {})
    facets = {g: cache.setdefault(g, [(grains.facet(grains.index[g], fi), h) for fi, (_, h, _) in
                                      enumerate(grains.faces[grains.index[g]])]) for g in interior}
    th = np.radians(deg)
    axis = np.array([np.sin(th), 0.0, np.cos(th)])
    lmp = open_lammps(tmp_path, data, E_R, fix_line(PL, axis, f"force {force}"))
    Cm = ti_stiffness(**PL, a=axis)
    G = rng.uniform(-1e-3, 1e-3, (3, 3))    # round-off floor: 1e-18 m / (1e-3 h)
    eps, W = 0.5 * (G + G.T), 0.5 * (G - G.T)
    Q = expm_skew(W)
    impose(lmp, grains, N, Q @ (np.eye(3) + eps), Q)
    lmp.command("run 0 post no")
    n = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:n]
    f = lmp.numpy.extract_atom("f")[:n]
    t = lmp.numpy.extract_atom("torque")[:n]
    s = lmp.numpy.extract_compute("gs", 1, 2)[:n]
    sig = np.einsum("ijkl,kl->ij", Cm, eps)
    stress = max(np.abs(sig).max(), E_R * np.abs(eps).max())
    Vmean = np.mean(grains.volume)
    worst_f = worst_t = worst_s = 0.0
    checked = 0
    for k in range(n):
        g = int(ids[k])
        if g not in interior:
            continue
        checked += 1
        V = grains.volume[grains.index[g]]
        Vs = V if per_grain else Vmean
        fbond, size = stress * Vs ** (2 / 3), Vs ** (1 / 3)
        worst_f = max(worst_f, np.linalg.norm(f[k]) / fbond)
        want = sig.copy()
        torque = np.zeros(3)
        for (area, _, nrm), h in facets[g]:
            want += area * h / (2 * V) * 0.5 * (np.outer(sig @ nrm, eps @ nrm) +
                                                 np.outer(eps @ nrm, sig @ nrm))
            # the facet force acts half a jump (eps h n / 2) from the facet centroid
            torque += 0.5 * h * area * np.cross(eps @ nrm, sig @ nrm)
        worst_t = max(worst_t, np.linalg.norm(t[k] - Q @ torque) / (fbond * size))
        sv = s[k]
        S = np.array([[sv[0], sv[3], sv[4]], [sv[3], sv[1], sv[5]], [sv[4], sv[5], sv[2]]])
        worst_s = max(worst_s, np.abs(Q.T @ S @ Q - want).max())
    lmp.close()
    return checked, worst_f, worst_t, worst_s / np.abs(sig).max()


def deep_interior(grains):
    """Grains with no surface face whose neighbours have none either.  The symmetric form
    interpolates a surface facet's displacement from the grain's own gradient, so the
    consistent nodal forces of a surface traction reach the neighbours of surface grains."""
    surf = {gid for gid in grains.ids if any(t <= 0 for t, _, _ in grains.faces[grains.index[gid]])}
    return {gid for gid in grains.ids if gid not in surf and
            not any(t in surf for t, _, _ in grains.faces[grains.index[gid]] if t > 0)}


def symmetric_patch_errors(tmp_path, data, grains, interior, E_R, deg, rng):
    """The patch test of the symmetric form: its fictitious forces act at the nuclei, so the
    second-order terms of the deformed configuration depend on the estimator weights.
    Instead of predicting them, remove them: positions are affine and the estimate is exact,
    so the Love-Weber stress and the torque of an interior grain are exactly quadratic in
    the displacement gradient G (along one direction), and 4 S(G/2) - S(G) is their linear
    part alone: C : eps for the stress, zero for the torque.  Forces: equilibrium at G.
    Returns (interior grains checked, force, torque, stress errors) as affine_patch_errors."""
    N = grains.nuclei()
    th = np.radians(deg)
    axis = np.array([np.sin(th), 0.0, np.cos(th)])
    lmp = open_lammps(tmp_path, data, E_R, fix_line(PL, axis, "force symmetric"))
    Cm = ti_stiffness(**PL, a=axis)
    G = rng.uniform(-1e-3, 1e-3, (3, 3))
    eps, W = 0.5 * (G + G.T), 0.5 * (G - G.T)
    Q = expm_skew(W)
    n = lmp.extract_global("nlocal")
    out = {}
    for scale in (1.0, 0.5):
        impose(lmp, grains, N, Q @ (np.eye(3) + scale * eps), Q)
        lmp.command("run 0 post no")
        # by grain ID (a run may sort the atoms)
        order = np.argsort(lmp.numpy.extract_atom("id")[:n])
        out[scale] = (lmp.numpy.extract_atom("f")[:n][order].copy(),
                      lmp.numpy.extract_atom("torque")[:n][order].copy(),
                      lmp.numpy.extract_compute("gs", 1, 2)[:n][order].copy())
    ids = np.sort(lmp.numpy.extract_atom("id")[:n])
    lmp.close()
    sig = np.einsum("ijkl,kl->ij", Cm, eps)
    stress = max(np.abs(sig).max(), E_R * np.abs(eps).max())
    Vmean = np.mean(grains.volume)
    fbond, size = stress * Vmean ** (2 / 3), Vmean ** (1 / 3)
    worst_f = worst_t = worst_s = 0.0
    checked = 0
    for k in range(n):
        if int(ids[k]) not in interior:
            continue
        checked += 1
        worst_f = max(worst_f, np.linalg.norm(out[1.0][0][k]) / fbond)
        t = 4 * out[0.5][1][k] - out[1.0][1][k]
        worst_t = max(worst_t, np.linalg.norm(t) / (fbond * size))
        sv = 4 * out[0.5][2][k] - out[1.0][2][k]
        S = np.array([[sv[0], sv[3], sv[4]], [sv[3], sv[1], sv[5]], [sv[4], sv[5], sv[2]]])
        worst_s = max(worst_s, np.abs(Q.T @ S @ Q - sig).max())
    return checked, worst_f, worst_t, worst_s / np.abs(sig).max()


@pytest.mark.parametrize("force", ["symmetric", "average", "compact", "lever"])
def test_patch_test_ti(box, tmp_path, force):
    """Affine strain (with a finite rotation) on 1000 Voronoi grains: interior grains in
    equilibrium to 1e-10 of a bond force and their Love-Weber stress = C : eps to 1e-10,
    at isotropy-plane orientations 0, 30, 60, 90 degrees and E_R = E1, E2, E1/2.
    Second-order terms of the deformed configuration are predicted, not tolerated: the
    facet force acts at the midpoint of the two facet points, half a jump eps h n from
    the centroid, which adds (1/2V) sum A h sym(sigma n (x) eps n) to the stress and
    sum A h/2 (eps n) x (sigma n) to the torque (zero for the springs alone); for the
    symmetric form they are removed by extrapolation (symmetric_patch_errors)."""
    grains = Grains(box)
    interior = set(grains.ids[grains.interior()])
    deep = deep_interior(grains)
    rng = np.random.default_rng(8)
    for E_R in (PL["E1"], PL["E2"], 0.5 * PL["E1"]):
        for deg in (0, 30, 60, 90):
            if force == "symmetric":
                checked, ef, et, es = symmetric_patch_errors(tmp_path, box, grains, deep,
                                                             E_R, deg, rng)
            else:
                checked, ef, et, es = affine_patch_errors(tmp_path, box, grains, interior, E_R,
                                                          deg, force, rng)
            print(f"{force} E_R {E_R:.3g} {deg} deg: interior {checked}, force {ef:.2e}, "
                  f"torque {et:.2e}, stress {es:.2e}")
            assert checked > (200 if force == "symmetric" else 500)
            assert ef < 1e-10, (E_R, deg, ef)
            assert et < 1e-10, (E_R, deg, et)
            assert es < 1e-10, (E_R, deg, es)


def face_patch_residuals(tmp_path, data, grains, force):
    """The patch test with tractions: a uniform uniaxial stress along z (isotropy plane at
    30 degrees from z in the x-z plane, E_R = E1), imposed as an affine field on the
    nuclei, with its traction sigma n on every surface face applied to the face's grain as
    a force (as LDEM applies loads: fix point/load, fix addforce); the x and y faces are
    traction-free.  Returns, over the grains of the two layers at the faces (the surface
    grains and their bonded neighbours): the RMS and the largest of |f + f_load| over a
    bond force (the stress times the mean grain size squared), the RMS at the free faces
    alone (more than 3 grain sizes from the z faces), the largest error of the Love-Weber
    grain stress over the stress there, and how many grains were checked."""
    N = grains.nuclei()
    th = np.radians(30.0)
    axis = np.array([np.sin(th), 0.0, np.cos(th)])
    Cm = ti_stiffness(**PL, a=axis)
    # the strain of sigma = s e_z e_z: C inverted on symmetric tensors (Voigt, tensor shear)
    pairs = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    Cv = np.array([[Cm[a][b][c][d] * (1.0 if c == d else 2.0) for (c, d) in pairs]
                   for (a, b) in pairs])
    ev = np.linalg.solve(Cv, np.array([0, 0, -1e6, 0, 0, 0]))
    eps = np.zeros((3, 3))
    for v, (a, b) in zip(ev, pairs):
        eps[a, b] = eps[b, a] = v
    sig = np.einsum("ijkl,kl->ij", Cm, eps)
    assert abs(sig[2, 2] + 1e6) < 1e-3 and np.abs(sig[:2, :]).max() < 1e-3
    lmp = open_lammps(tmp_path, data, PL["E1"], fix_line(PL, axis, f"force {force}"))
    impose(lmp, grains, N, np.eye(3) + eps, np.eye(3))
    lmp.command("run 0 post no")
    n = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:n].copy()
    f = lmp.numpy.extract_atom("f")[:n].copy()
    s = lmp.numpy.extract_compute("gs", 1, 2)[:n].copy()
    lmp.close()
    return face_residuals(grains, sig, ids, f, s)


def face_residuals(grains, sig, ids, f, s):
    """The measures of face_patch_residuals from the forces f and grain stresses s."""
    n = len(ids)
    surf = {g for g in grains.ids if any(t <= 0 for t, _, _ in grains.faces[grains.index[g]])}
    near = surf | {g for g in grains.ids
                   if any(t in surf for t, _, _ in grains.faces[grains.index[g]] if t > 0)}
    size = np.cbrt(np.mean(grains.volume))
    lo, hi = grains.x.min(axis=0), grains.x.max(axis=0)
    fbond = 1e6 * size ** 2
    res, free, stress = [], [], []
    for k in range(n):
        g = int(ids[k])
        if g not in near:
            continue
        kk = grains.index[g]
        load = np.zeros(3)
        for fi, (t, _, _) in enumerate(grains.faces[kk]):
            if t <= 0:
                area, _, nrm = grains.facet(kk, fi)
                load += area * sig @ nrm
        r = np.linalg.norm(f[k] + load) / fbond
        res.append(r)
        if lo[2] + 3 * size < grains.x[kk][2] < hi[2] - 3 * size:
            free.append(r)
            S = np.array([[s[k][0], s[k][3], s[k][4]], [s[k][3], s[k][1], s[k][5]],
                          [s[k][4], s[k][5], s[k][2]]])
            stress.append(np.abs(S - sig).max() / 1e6)
    res, free = np.array(res), np.array(free)
    return (np.sqrt(np.mean(res ** 2)), res.max(), np.sqrt(np.mean(free ** 2)), max(stress),
            len(res))


@pytest.mark.parametrize("force", ["average", "compact", "lever", "symmetric",
                                   "symmetric slivers yes"])
def test_patch_test_with_face_tractions(box, tmp_path, force):
    """The patch test at the faces: a uniform stress, with its face tractions applied to the
    surface grains as forces.  The facet-force forms leave every grain in equilibrium,
    surface grains included (the springs and the facet forces both act on the bonds, so
    both count the volume between the nuclei), and their grain stress at the free faces is
    exact up to the second-order terms of the imposed field (3e-5 of the stress here).  The
    symmetric form cannot (doc/fictitious_stress.md 7, "At the specimen's faces": no energy
    of its form passes this test), so its two layers at the faces carry self-equilibrated
    forces; measured 2026-12-21: RMS 0.160 and at most 0.47 of a bond force over all faces,
    RMS 0.125 at the free faces, surface-grain stresses there up to 11 % off.  Its bounds
    here are that measurement with a margin, so that the defect does not grow unnoticed."""
    grains = Grains(box)
    rms, worst, rms_free, es, checked = face_patch_residuals(tmp_path, box, grains, force)
    print(f"{force}: {checked} grains at the faces, residual RMS {rms:.3e}, largest "
          f"{worst:.3e} of a bond force; free faces RMS {rms_free:.3e}, grain stress off by "
          f"up to {es:.2e}")
    assert checked > 400
    if force == "symmetric":
        assert 0.05 < rms < 0.2 and worst < 0.6 and rms_free < 0.16 and es < 0.15
    elif force == "symmetric slivers yes":
        # the lattice's energy of the slivers restored (with the grains' least-squares
        # strain): at the free faces the strain part of the defect cancels (measured
        # 2026-12-21: RMS 0.038 there, against 0.125 without; surface-grain stresses
        # within 3.2 %, against 11 %); at the loaded faces the tractions reach the grains'
        # neighbours through it, and the residual grows there (RMS 0.42 over all faces,
        # at most 1.4 bond forces, against 0.16 and 0.47 without)
        assert rms_free < 0.06 and es < 0.05
        assert rms > 0.2
    else:
        assert worst < 1e-9
        assert es < 1e-4


@pytest.mark.parametrize("consts,message", [
    (dict(E1=30e9, E2=70e9, G12=20e9, nu12=0.6, nu23=0.3), r"1 - nu23 - 2 nu12\^2 E2/E1"),
    (dict(E1=30e9, E2=-70e9, G12=20e9, nu12=0.2, nu23=0.3), r"E2 must be positive"),
    (dict(E1=30e9, E2=70e9, G12=0, nu12=0.2, nu23=0.3), r"G12 must be positive"),
    (dict(E1=30e9, E2=70e9, G12=20e9, nu12=0.2, nu23=1.2), r"nu23 must lie in"),
])
def test_bad_constants(box, tmp_path, consts, message):
    import re
    script = HEAD + READ_DATA.format(file=str(box)) + "\nbond_style rbsn/aniso\nbond_coeff * 50e9\n" + \
        fix_line(consts, (0, 0, 1)) + "run 0\n"
    res = run_lammps(script, tmp_path, timeout=60)
    assert res.returncode != 0
    assert re.search(message, res.error_message() or ""), res.error_message()


@pytest.mark.parametrize("extra,message", [
    ("force bogus", r"force must be 'average', 'symmetric', 'compact' or 'lever', not bogus"),
    ("cond 0.5", r"cond must be > 1"),
    ("axis 0 0 0", r"axis must be a non-zero vector"),
    ("wobble 1", r"Unknown fix fictitious-stress keyword wobble"),
    ("force symmetric check maybe", r"check must be 'error', 'warn' or 'no', not maybe"),
    ("force symmetric check/iterations 2", r"check/iterations must be between 4 and 10000"),
    ("check error", r"check needs force symmetric"),
    ("slivers yes", r"slivers needs force symmetric"),
    ("force symmetric slivers maybe", r"[Bb]oolean"),
])
def test_bad_keywords(box, tmp_path, extra, message):
    import re
    script = HEAD + READ_DATA.format(file=str(box)) + "\nbond_style rbsn/aniso\nbond_coeff * 50e9\n" + \
        fix_line(PL, (0, 0, 1), extra) + "run 0\n"
    res = run_lammps(script, tmp_path, timeout=60)
    assert res.returncode != 0
    assert re.search(message, res.error_message() or ""), res.error_message()


@pytest.mark.parametrize("force", ["average", "compact", "symmetric"])
def test_parallel(box, tmp_path, force):
    """With the fictitious stress: the forces of one state are the same on 1 and 2 ranks
    (1e-13), and after 100 steps 1 vs 2 ranks, newton bond on and off agree as closely as
    the summation order allows (see test_rbsn.test_parallel_and_newton). The compact form
    also needs the neighbours' strain estimates on the ghosts."""
    import test_rbsn
    fixcmd = fix_line(PL, (0.5, 0.0, 0.8660254037844386), f"force {force}")
    orig = test_rbsn.DYN
    test_rbsn.DYN = orig.replace("fix 1 all nve/grain", fixcmd + "fix 1 all nve/grain")
    try:
        ref = test_rbsn.forces_after(tmp_path, box, 1, "on", tag="1on")
        fscale = np.abs(ref[:, 1:4]).max()
        for nprocs, newton in ((1, "off"), (2, "on"), (2, "off")):
            got = test_rbsn.forces_after(tmp_path, box, nprocs, newton, tag=f"{nprocs}{newton}")
            df = np.abs(got[:, 1:4] - ref[:, 1:4]).max() / fscale
            print(f"fictitious stress, {nprocs} ranks, newton bond {newton}: {df:.2e}")
            assert df <= (1e-13 if nprocs == 1 else 1e-9), (nprocs, newton, df)
    finally:
        test_rbsn.DYN = orig
    a, b = test_rbsn.same_state_forces(tmp_path, "f1on.restart", fixcmd)
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-13 * fscale


@pytest.mark.parametrize("force", ["average", "compact"])
def test_single_grain_perturbation(box, tmp_path, force):
    """One interior grain translated by a small u, all others at rest: the fictitious force
    on it (with the fix minus without) equals the form's formula, evaluated here from the
    data file alone. With G_X the least-squares gradient of grain X (nonzero for the moved
    grain and its neighbours), sigma_X = (C - E_R I) : sym(G_X), and per facet of normal n
    (outward from the moved grain i, neighbour j, nucleus distance h, area A):
      average: F = A/2 (sigma_i + sigma_j) n
      compact: F = A/2 [(sigma_i + sigma_j) n + Q'(n) (d_i + d_j)],
               d_X = -u/h - G_X n (nucleus jump minus the estimate's normal part),
               Q'(n) v = ((C - E_R I) : sym(v n)) n.
    The two forms differ by about the lattice stiffness here, so each fails the other's
    formula; a wrong frame, sign or ghost value in either fails its own."""
    grains = Grains(box)
    E_R = PL["E1"]
    axis = np.array([np.sin(0.6), 0.3, np.cos(0.6)])
    axis /= np.linalg.norm(axis)
    Cm = ti_stiffness(**PL, a=axis)
    I4 = 0.5 * (np.einsum("ik,jl->ijkl", np.eye(3), np.eye(3)) +
                np.einsum("il,jk->ijkl", np.eye(3), np.eye(3)))
    Cf = Cm - E_R * I4
    # the moved grain: the interior grain nearest the centre
    interior = grains.interior()
    k0 = interior[np.argmin(np.linalg.norm(grains.x[interior] - grains.x.mean(axis=0), axis=1))]
    gid = int(grains.ids[k0])
    size = np.mean(grains.volume) ** (1 / 3)
    u = 1e-7 * size * np.array([0.8, -0.5, 0.3])

    def bonds_of(k):
        out = []
        for f, (nb, h, _) in enumerate(grains.faces[k]):
            if nb > 0:
                area, _, nrm = grains.facet(k, f)
                out.append((grains.index[nb], h, area, nrm))
        return out

    def gradient(k):
        """G of grain k when grain k0 moves by u (nucleus displacements, reference frame)."""
        S, M = np.zeros((3, 3)), np.zeros((3, 3))
        for j, h, area, nrm in bonds_of(k):
            w, d0 = area / h, h * nrm
            du = (u if j == k0 else np.zeros(3)) - (u if k == k0 else np.zeros(3))
            S += w * np.outer(du, d0)
            M += w * np.outer(d0, d0)
        return S @ np.linalg.inv(M)

    Gi = gradient(k0)
    si = np.einsum("ijkl,kl->ij", Cf, 0.5 * (Gi + Gi.T))
    want = {"average": np.zeros(3), "compact": np.zeros(3)}
    for j, h, area, nrm in bonds_of(k0):
        Gj = gradient(j)
        sj = np.einsum("ijkl,kl->ij", Cf, 0.5 * (Gj + Gj.T))
        F = 0.5 * area * (si + sj) @ nrm
        want["average"] += F
        for G in (Gi, Gj):
            d = -u / h - G @ nrm
            F += 0.5 * area * np.einsum("ijkl,k,l,j->i", Cf, d, nrm, nrm)
        want["compact"] += F

    def force_on_grain(fixcmd):
        lmp = open_lammps(tmp_path, box, E_R, fixcmd)    # grains at their reference
        ids = lmp.numpy.extract_atom("id")
        x = lmp.numpy.extract_atom("x")
        k = int(np.nonzero(ids[:lmp.extract_global("nlocal")] == gid)[0][0])
        x[k][:] += u
        lmp.command("run 0 post no")
        f = lmp.numpy.extract_atom("f")[k].copy()
        lmp.close()
        return f

    got = force_on_grain(fix_line(PL, axis, f"force {force}")) - force_on_grain("")
    print(f"{force}: fictitious force on the moved grain {got}, formulas {want}")
    scale = np.linalg.norm(want[force])
    assert scale > 1e-2 * E_R * size * np.linalg.norm(u)
    assert np.linalg.norm(got - want[force]) < 1e-6 * scale, (got, want)
    assert np.linalg.norm(want["compact"] - want["average"]) > 0.1 * scale


def test_two_fixes_on_the_same_grains_is_an_error(box, tmp_path):
    """A grain has one TI stiffness: a second fix fictitious-stress on any of the same
    grains is an error; on disjoint groups both are allowed."""
    base = HEAD + READ_DATA.format(file=str(box)) + "\nbond_style rbsn/aniso\nbond_coeff * 50e9\n"
    line = fix_line(PL, (0, 0, 1))
    res = run_lammps(base + line + line.replace("fix ", "fix 2nd", 1) + "run 0\n", tmp_path,
                     timeout=60)
    assert res.returncode != 0
    assert "act on the same grains" in (res.error_message() or ""), res.output[-1500:]
    split = ("region lo block INF INF INF INF INF 0.025 units box\ngroup lo region lo\n"
             "group hi subtract all lo\n")
    two = line.replace(" all ", " lo ", 1) + line.replace("fix ", "fix 2nd", 1).replace(" all ", " hi ", 1)
    res = run_lammps(base + split + two + "run 0\n", tmp_path, timeout=60)
    assert res.returncode == 0, res.output[-1500:]


def test_one_pass_of_springs_and_facet_forces_equals_two(box, tmp_path):
    """Force average without breakable bonds applies the springs and the fictitious facet
    forces in one pass after the fix's stresses (BondRBSNAniso::springs_and_traction); with
    breakable bonds the springs come first, in the bond loop, and the fix adds its forces
    in a pass of its own (it decides ruptures on the total force).  Strengths too high to
    reach make the two paths the same physics: after 30 steps of random velocities and spins
    the forces, torques, energies (kinetic, bond, fictitious) and pressure (the bond style's
    virial and the fix's) agree to the round-off of the summation order (1e-9, as 1 and 2
    ranks), on 1 rank with newton bond on and on 2 ranks with newton bond off.  A spring or
    facet force lost, doubled, or applied at the wrong point, or a virial or energy tallied
    twice or not at all, fails by orders of magnitude."""
    import test_rbsn
    fixcmd = fix_line(PL, (0.5, 0.0, 0.8660254037844386))
    never = "sigma_t 1e30 c 1e30 phi 30 kc 1e9 phi_r 20"
    out = {}
    for tag, coeff, nprocs, newton in (("two", never, 1, "on"), ("one", "", 1, "on"),
                                       ("one2", "", 2, "off")):
        dyn = test_rbsn.DYN.replace("bond_coeff * 50e9", f"bond_coeff * 50e9 {coeff}")
        dyn = dyn.replace("fix 1 all nve/grain", fixcmd + "fix 1 all nve/grain")
        dyn = dyn.replace("thermo_style custom step ke c_er ebond v_etot c_dt",
                          "thermo_style custom step ke c_er ebond v_etot c_dt f_fs press")
        script = f"newton on {newton}\n" + HEAD + READ_DATA.format(file=str(box)) + dyn.format(
            seed=77, seed2=78, seed3=79, factor=0.5, every=30, T=7.5e18, L=2e-7) + f"""
run 30
write_dump all custom {tag}.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g
"""
        res = run_lammps(script, tmp_path, nprocs=nprocs, timeout=300)
        assert res.returncode == 0, res.output[-3000:]
        rows = ldemtest.thermo_rows(res.stdout)
        out[tag] = (np.loadtxt(tmp_path / f"{tag}.dump", skiprows=9), rows[max(rows)])
    ref, th_ref = out["two"]
    fscale, tscale = np.abs(ref[:, 1:4]).max(), np.abs(ref[:, 4:7]).max()
    for tag in ("one", "one2"):
        got, th = out[tag]
        df = np.abs(got[:, 1:4] - ref[:, 1:4]).max() / fscale
        dt = np.abs(got[:, 4:7] - ref[:, 4:7]).max() / tscale
        # thermo after the step: ke c_er ebond v_etot c_dt f_fs press
        rel = [abs(th[k] - th_ref[k]) / abs(th_ref[k]) for k in (0, 2, 5, 6)]
        print(f"{tag}: forces {df:.2e}, torques {dt:.2e}, ke ebond f_fs press {rel}")
        assert df < 1e-9 and dt < 1e-9, (tag, df, dt)
        assert max(rel) < 1e-9, (tag, rel)
    # the check has teeth: the fictitious energy is a few per cent of the spring energy
    # (3 % in this velocity field, which is mostly spins), 1e10 times the tolerance
    assert abs(th_ref[5]) > 0.01 * abs(th_ref[2]), th_ref


def test_respa_is_an_error(box, tmp_path):
    """r-RESPA calls pre_reverse at every level: the fix refuses it (else its forces, and
    with force average the springs, would be applied more than once per step)."""
    script = HEAD + READ_DATA.format(file=str(box)) + "\nbond_style rbsn/aniso\nbond_coeff * 50e9\n" + \
        fix_line(PL, (0, 0, 1)) + "fix 1 all nve/grain\nrun_style respa 2 2 bond 1 pair 2\nrun 0\n"
    res = run_lammps(script, tmp_path, timeout=60)
    assert res.returncode != 0
    assert "cannot be used with run_style respa" in (res.error_message() or ""), res.output[-1500:]
