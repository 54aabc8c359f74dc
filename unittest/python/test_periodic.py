"""Periodic specimens (ldem-voronoi --periodic): LAMMPS reads them with boundary p, bonds
cross the boundary, and in a box periodic in all three directions every grain is an
interior grain: under a homogeneous deformation of the box (every nucleus following it,
every grain turned by the continuum rotation) every grain is in equilibrium and carries
the stress C : eps, with either force form of fix fictitious-stress.  A periodic file read with a non-periodic boundary is refused."""
import numpy as np
import pytest

from ldemtest import READ_DATA, Grains, impose, open_lammps, run_lammps, run_voronoi
from test_fictitious import ti_stiffness

ASAN = dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3)
AXIS = np.array([1.0, 2.0, 2.0]) / 3.0
D = 1e-3    # grain size (m)


def head(boundary="p p p", cut=2.5 * D):
    return f"""units si
atom_style grain
atom_modify map array
boundary {boundary}
comm_modify cutoff {cut}
special_bonds lj 0 1 1 coul 0 1 1
"""


@pytest.fixture(scope="module")
def pbox(tmp_path_factory):
    d = tmp_path_factory.mktemp("pbox")
    run_voronoi(["--box", 8 * D, 7 * D, 6 * D, "--periodic", "xyz", "--grains", 336, "--seed", 3,
                 "--lloyd", 5, "--quiet", "-o", "p.data"], d)
    return d, d / "p.data"


def test_periodic_data_file(pbox):
    """The box is one period (no margin), every face is a bond, every grain inside."""
    d, data = pbox
    text = data.read_text().split("\n")
    assert "#   boundary p p p    (this specimen is periodic)" in text
    lo = {}
    for line in text:
        w = line.split()
        if len(w) == 4 and w[2].endswith("lo"):
            lo[w[2][0]] = (float(w[0]), float(w[1]))
    assert lo["x"] == pytest.approx((-4 * D, 4 * D), rel=1e-15)
    assert lo["z"] == pytest.approx((-3 * D, 3 * D), rel=1e-15)
    nfaces = int(next(line.split()[0] for line in text if line.endswith(" faces")))
    nbonds = int(next(line.split()[0] for line in text if line.endswith(" bonds")))
    assert nfaces == 2 * nbonds    # no surface faces


def strained(workdir, data, form, eps, tag, nprocs=1):
    """Per-grain force, torque and grain stress after straining the (triclinic) periodic
    box by the symmetric strain eps (Voigt xx yy zz yz xz xy, tensor shears) with remap:
    every grain moves affinely, none rotates."""
    e = eps
    script = head() + READ_DATA.format(file=str(data)) + f"""
change_box all triclinic
bond_style rbsn/aniso
bond_coeff * {ASAN['E1']}
fix fs all fictitious-stress {ASAN['E1']} {ASAN['E2']} {ASAN['G12']} {ASAN['nu12']} {ASAN['nu23']} axis {AXIS[0]} {AXIS[1]} {AXIS[2]} force {form}
compute gs all grain-stress
run 0 post no
variable lx equal lx
variable ly equal ly
variable lz equal lz
change_box all x scale {1 + e[0]} y scale {1 + e[1]} z scale {1 + e[2]} yz delta $({2 * e[3]}*v_lz) xz delta $({2 * e[4]}*v_lz) xy delta $({2 * e[5]}*v_ly) remap units box
run 0 post no
write_dump all custom {tag}.dump id fx fy fz tqx tqy tqz c_gs[1] c_gs[2] c_gs[3] c_gs[4] c_gs[5] c_gs[6] modify sort id format float %.17g
"""
    res = run_lammps(script, workdir, nprocs=nprocs, name=f"in.{tag}")
    assert res.returncode == 0, res.output[-2500:]
    rows = np.loadtxt(workdir / f"{tag}.dump", skiprows=9)
    return rows[:, 1:4], rows[:, 4:7], rows[:, 7:13]


def homogeneous(tmp_path, data, form, G, scales=(1.0, 0.5)):
    """The periodic box deformed by x -> (I + s G) x (G upper triangular: the box stays a
    LAMMPS triclinic box) for each s of scales, every grain's nucleus following the box,
    the grain turned by the continuum rotation expm(s W), W = skew(G): forces, torques and
    grain stresses by grain ID, for each s."""
    from scipy.linalg import expm
    grains = Grains(data)
    N = grains.nuclei()
    lmp = open_lammps(tmp_path, head(), data, f"""change_box all triclinic
bond_style rbsn/aniso
bond_coeff * {ASAN['E1']}
fix fs all fictitious-stress {ASAN['E1']} {ASAN['E2']} {ASAN['G12']} {ASAN['nu12']} {ASAN['nu23']} axis {AXIS[0]} {AXIS[1]} {AXIS[2]} force {form}
compute gs all grain-stress
run 0 post no""")

    def box():
        lo, hi, xy, yz, xz, _, _ = lmp.extract_box()
        lo, hi = np.array(lo), np.array(hi)
        return lo, np.array([[hi[0] - lo[0], xy, xz], [0, hi[1] - lo[1], yz], [0, 0, hi[2] - lo[2]]])

    lo0, H0 = box()
    out = {}
    for s in scales:
        H = (np.eye(3) + s * G) @ H0
        lmp.command(f"change_box all x final {lo0[0]} {lo0[0] + H[0, 0]} y final {lo0[1]} "
                    f"{lo0[1] + H[1, 1]} z final {lo0[2]} {lo0[2] + H[2, 2]} xy final {H[0, 1]} "
                    f"xz final {H[0, 2]} yz final {H[1, 2]} remap units box")
        lo, Hn = box()
        F = Hn @ np.linalg.inv(H0)
        assert np.allclose(F, np.eye(3) + s * G, atol=1e-14)
        Q = expm(s * 0.5 * (G - G.T))
        impose(lmp, grains, F, Q, N)
        x = lmp.numpy.extract_atom("x")
        x[:lmp.extract_global("nlocal")] += lo - F @ lo0    # x -> lo + F (x - lo0)
        lmp.command("run 0 post no")
        n = lmp.extract_global("nlocal")
        order = np.argsort(lmp.numpy.extract_atom("id")[:n])
        out[s] = (lmp.numpy.extract_atom("f")[:n][order].copy(),
                  lmp.numpy.extract_atom("torque")[:n][order].copy(),
                  lmp.numpy.extract_compute("gs", 1, 2)[:n][order][:, :6].copy(), Q)
    lmp.close()
    return out


@pytest.mark.parametrize("form", ["symmetric", "average"])
def test_homogeneous_strain_every_grain_in_equilibrium(pbox, tmp_path, form):
    """Normal and shear strains and a rotation of the periodic box, isotropy plane oblique:
    the linear part of every grain's force and torque vanishes to 1e-8 of a facet force,
    and every grain's stress is C : eps to 1e-8: in a periodic box every grain is an
    interior grain.  (The linear part is 4 F(G/2) - F(G), free of the second-order terms
    of the corotational kinematics.)"""
    _, data = pbox
    G = np.array([[1.0, 0.8, -0.5], [0.0, -0.6, 0.9], [0.0, 0.0, 0.3]]) * 1e-4
    out = homogeneous(tmp_path, data, form, G)
    F1, T1, S1, Q = out[1.0]
    F2, T2, S2, _ = out[0.5]
    F, T, S = 4 * F2 - F1, 4 * T2 - T1, 4 * S2 - S1
    eps = 0.5 * (G + G.T)
    sig = np.einsum("ijkl,kl->ij", ti_stiffness(**ASAN, a=AXIS), eps)
    sv = np.array([sig[0, 0], sig[1, 1], sig[2, 2], sig[0, 1], sig[0, 2], sig[1, 2]])
    smax = np.abs(sv).max()
    f_scale = smax * D * D    # a facet force
    ef, et = np.abs(F).max() / f_scale, np.abs(T).max() / (f_scale * D)
    es = np.abs(S - sv).max() / smax
    print(f"{form}: {len(F)} grains, linear part: max |F| / facet force {ef:.2e}, max |T| / "
          f"(facet force d) {et:.2e}, max |sigma - C:eps| / |sigma| {es:.2e}; at G: max |F| "
          f"{np.abs(F1).max() / f_scale:.2e}")
    # the second-order part is there (1.8e-4 of the stress), and the extrapolation removes
    # it; what is left is the third order (~G^2) and round-off (~1e-16 / G)
    assert np.abs(S1 - sv).max() > 1e-5 * smax
    assert ef < 1e-8 and et < 1e-8 and es < 1e-8


def test_two_ranks_same_forces(pbox):
    """2 ranks, bonds across the periodic boundary and across ranks: the same stresses."""
    d, data = pbox
    eps = np.array([1.0, -0.6, 0.3, 0.4, -0.5, 0.7]) * 1e-4
    _, _, S1 = strained(d, data, "symmetric", eps, "r1")
    _, _, S2 = strained(d, data, "symmetric", eps, "r2", nprocs=2)
    assert np.abs(S2 - S1).max() < 1e-9 * np.abs(S1).max()


def test_periodic_file_needs_periodic_boundary(pbox, tmp_path):
    """Read with boundary s s s, the grains across the boundary are a box length apart."""
    _, data = pbox
    script = head("s s s", cut=0.02) + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * {ASAN['E1']}
run 0 post no
"""
    res = run_lammps(script, tmp_path)
    assert res.returncode != 0
    assert "needs boundary p along its periodic" in res.output, res.output[-1500:]
