"""Bond rupture in bond_style rbsn/aniso inside LAMMPS (the fracture issue).

Two cube grains: Eq. 1 in the real bond loop, the broken facet as a compression-only
Coulomb contact, the rupture in compute rbsn/fracture and dump local, restart of the broken
state.  A 3 x 3 x 3 cube lattice under an affine strain with fix fictitious-stress: the
criterion sees the total facet force (springs + fictitious), and compute grain-stress's
cleavage-plane columns.  Bad input.
"""
import math
import os
import re

import numpy as np
import pytest

import ldemtest
from ldemtest import cube_lattice, run_lammps

HEAD = ldemtest.LATTICE_HEAD
A = 0.01                     # cube edge (m): facet area 1e-4 m2, h = 0.01 m
E_R = 50e9
SIGMA_T, COH, PHI = 10e6, 30e6, 30.0
KC, PHI_R = 2e9, 20.0
KN = E_R * A * A / A         # E A / h
BREAK = f"sigma_t {SIGMA_T} c {COH} phi {PHI} kc {KC} phi_r {PHI_R}"


def two_cubes(tmp_path, extra=""):
    data = tmp_path / "two.data"
    data.write_text(cube_lattice(2, 1, 1, a=A))
    return ldemtest.open_lammps(tmp_path, HEAD, data, f"""bond_style rbsn/aniso store/local brk 1
bond_coeff * {E_R} {BREAK}
compute frac all rbsn/fracture
dump brk all local 1 breaks.dump f_brk[1] f_brk[2] f_brk[3] f_brk[4] f_brk[5] f_brk[6] f_brk[7]
thermo_style custom step c_frac[1] c_frac[2] c_frac[3] c_frac[4]
run 0 post no
""" + extra)


def move_and_force(lmp, d):
    """Grain 2 at its reference position + d; returns the force on grain 1 after run 0."""
    ids = lmp.numpy.extract_atom("id")
    x = lmp.numpy.extract_atom("x")
    for k in range(lmp.extract_global("nlocal")):
        if ids[k] == 2:
            x[k][:] = np.array([1.5 * A, 0.5 * A, 0.5 * A]) + np.asarray(d)
        else:
            x[k][:] = [0.5 * A, 0.5 * A, 0.5 * A]
    lmp.command("run 0 post no")
    f = lmp.numpy.extract_atom("f")
    ids = lmp.numpy.extract_atom("id")
    return np.array(f[int(np.nonzero(ids == 1)[0][0])][:3])


def counts(lmp):
    return [lmp.extract_compute("frac", 0, 1)[k] for k in range(4)]


def test_opening_breaks_at_sigma_t_and_the_facet_becomes_a_contact(tmp_path):
    lmp = two_cubes(tmp_path)
    dcrit = SIGMA_T * A * A / KN
    f = move_and_force(lmp, [0.99 * dcrit, 0, 0])
    assert f[0] == pytest.approx(0.99 * SIGMA_T * A * A, rel=1e-9)
    assert counts(lmp) == [0, 0, 0, 1]
    f = move_and_force(lmp, [1.01 * dcrit, 0, 0])
    assert counts(lmp) == [1, 0, 1, 0]
    # one step (no integrator: nothing moves) hands the rupture to dump local
    lmp.command("run 1 post no")
    # a broken facet in tension carries nothing
    assert np.abs(f).max() == 0.0
    f = move_and_force(lmp, [3 * dcrit, 1e-6, 0])
    assert np.abs(f).max() == 0.0
    # closing (back where the faces are in contact, tangentially where they are): kc delta
    delta = 1e-7
    f = move_and_force(lmp, [-delta, 1e-6, 0])
    assert f[0] == pytest.approx(-KC * delta, rel=1e-9)
    assert abs(f[1]) < 1e-9 * KC * delta
    # sliding: mu N, grain 1 dragged along
    f = move_and_force(lmp, [-delta, 1e-6 + 1e-5, 0])
    assert f[0] == pytest.approx(-KC * delta, rel=1e-9)
    assert f[1] == pytest.approx(math.tan(math.radians(PHI_R)) * KC * delta, rel=1e-9)
    # the rupture was reported once, by dump local: step, ids, mode, position
    rows = []
    with open(tmp_path / "breaks.dump") as fh:
        lines = fh.read().split("\n")
    for i, line in enumerate(lines):
        if line.startswith("ITEM: ENTRIES"):
            j = i + 1
            while j < len(lines) and lines[j] and not lines[j].startswith("ITEM"):
                rows.append([float(v) for v in lines[j].split()])
                j += 1
    assert len(rows) == 1
    assert rows[0][1:4] == [1, 2, 1]
    assert rows[0][4] == pytest.approx(A, rel=1e-3)
    # restart keeps the broken state and the contact history
    lmp.command(f"write_restart {tmp_path / 'broken.restart'}")
    lmp.close()
    from lammps import lammps
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        l2 = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        l2.commands_string("""read_restart broken.restart
compute frac all rbsn/fracture
thermo_style custom step c_frac[1]
run 0 post no
""")
    finally:
        os.chdir(cwd)
    assert counts(l2) == [1, 0, 1, 0]
    f2 = np.array(l2.numpy.extract_atom("f")[int(np.nonzero(l2.numpy.extract_atom("id") == 1)[0][0])][:3])
    assert f2[0] == pytest.approx(-KC * delta, rel=1e-9)
    assert f2[1] == pytest.approx(math.tan(math.radians(PHI_R)) * KC * delta, rel=1e-9)
    l2.close()


def test_shear_under_compression_breaks_at_mohr_coulomb(tmp_path):
    lmp = two_cubes(tmp_path)
    sn = 20e6
    dn = -sn * A * A / KN
    tau = COH + sn * math.tan(math.radians(PHI))
    ds = tau * A * A / KN    # alpha = 1
    move_and_force(lmp, [dn, 0.995 * ds, 0])
    assert counts(lmp) == [0, 0, 0, 1]
    f = move_and_force(lmp, [dn, 1.005 * ds, 0])
    assert counts(lmp) == [0, 1, 1, 0]
    # the normal force carries over; the shear force is cut to mu N
    assert f[0] == pytest.approx(-sn * A * A, rel=1e-9)
    assert f[1] == pytest.approx(math.tan(math.radians(PHI_R)) * sn * A * A, rel=1e-9)
    lmp.close()


MAT = dict(E1=50e9, E2=50e9, G12=20e9, nu12=0.25, nu23=0.25)    # isotropic, nu = 0.25
C11 = 50e9 * 0.75 / (1.25 * 0.5)                                 # 60 GPa


def lattice(tmp_path, axis=(0.0, 0.0, 1.0), extra=""):
    data = tmp_path / "lat.data"
    data.write_text(cube_lattice(3, 3, 3, a=A, axis=axis))
    m = MAT
    return ldemtest.open_lammps(tmp_path, HEAD, data, f"""bond_style rbsn/aniso
bond_coeff * {E_R} {BREAK}
fix fs all fictitious-stress {m['E1']} {m['E2']} {m['G12']} {m['nu12']} {m['nu23']}
compute frac all rbsn/fracture
thermo_style custom step c_frac[1]
run 0 post no
""" + extra)


def strain(lmp, eps):
    """All grains moved with the affine field x -> (I + eps) x (no rotation)."""
    x = lmp.numpy.extract_atom("x")
    ids = lmp.numpy.extract_atom("id")
    for k in range(lmp.extract_global("nlocal")):
        g = int(ids[k]) - 1
        i, j, l = g % 3, (g // 3) % 3, g // 9
        x0 = np.array([(i + 0.5) * A, (j + 0.5) * A, (l + 0.5) * A])
        x[k][:] = x0 + eps @ x0
    lmp.command("run 0 post no")


def test_rupture_is_decided_on_the_total_facet_force(tmp_path):
    """Uniaxial strain along x: the x facets carry C11 eps A in total (E_R eps A in the
    springs).  Between the two thresholds only the total-force criterion breaks them."""
    eps_total, eps_spring = SIGMA_T / C11, SIGMA_T / E_R
    assert eps_total < eps_spring
    lmp = lattice(tmp_path)
    e = np.zeros((3, 3))
    e[0, 0] = 0.98 * eps_total
    strain(lmp, e)
    assert counts(lmp) == [0, 0, 0, 54]
    e[0, 0] = 0.5 * (eps_total + eps_spring)
    strain(lmp, e)
    # all 18 bonds normal to x break in tension, no other
    assert counts(lmp) == [18, 0, 18, 36]
    lmp.close()


def test_two_fixes_on_disjoint_groups_both_decide_on_the_total_force(tmp_path):
    """The same uniaxial strain on a 3 x 3 x 4 lattice whose lower and upper halves (two
    layers each, so every grain keeps an estimate) carry a fix fictitious-stress each:
    every bond normal to x lies in one half and must break on its total facet force, in
    both halves (24), and none before the strain.  Until 2026-12-21 only the last fix's
    group was checked on the total force; the other fix's bonds were checked on spring
    state never written for them (measured on that build: 7 of 75 bonds broke at the
    unstrained state)."""
    eps_total, eps_spring = SIGMA_T / C11, SIGMA_T / E_R
    data = tmp_path / "lat4.data"
    data.write_text(cube_lattice(3, 3, 4, a=A))
    m = MAT
    fs = f"fictitious-stress {m['E1']} {m['E2']} {m['G12']} {m['nu12']} {m['nu23']}"
    lmp = ldemtest.open_lammps(tmp_path, HEAD, data, f"""bond_style rbsn/aniso
bond_coeff * {E_R} {BREAK}
region lo block INF INF INF INF INF {2 * A} units box
group lo region lo
group hi subtract all lo
fix fs1 lo {fs}
fix fs2 hi {fs}
compute frac all rbsn/fracture
thermo_style custom step c_frac[1]
run 0 post no
""")
    assert counts(lmp) == [0, 0, 0, 75]
    e = np.zeros((3, 3))
    e[0, 0] = 0.5 * (eps_total + eps_spring)
    strain(lmp, e)
    assert counts(lmp) == [24, 0, 24, 51]
    lmp.close()


def test_grain_stress_cleavage_columns(tmp_path):
    th = math.radians(30.0)
    a = np.array([math.sin(th), 0.0, math.cos(th)])
    lmp = lattice(tmp_path, axis=tuple(a), extra="compute gs all grain-stress cleavage 5e6 20e6 25\n"
                  "variable s10 atom c_gs[10]\nthermo_style custom step c_frac[1]\n")
    e = np.array([[-1e-4, 0, 0], [0, 0, 0], [0, 0, 2e-5]])
    strain(lmp, e)
    lmp.commands_string("compute r all reduce max c_gs[12]\nthermo_style custom step c_r\nrun 0 post no")
    gs = lmp.numpy.extract_compute("gs", 1, 2)
    ids = lmp.numpy.extract_atom("id")
    k = int(np.nonzero(ids == 14)[0][0])    # the centre grain
    s = gs[k]
    S = np.array([[s[0], s[3], s[4]], [s[3], s[1], s[5]], [s[4], s[5], s[2]]])
    # isotropic C: sigma = lambda tr(eps) I + 2 G eps
    lam, G = 50e9 * 0.25 / (1.25 * 0.5), 20e9
    Sth = lam * np.trace(e) * np.eye(3) + 2 * G * e
    # to first order in the strain (the Love-Weber levers are the deformed ones)
    assert np.abs(S - Sth).max() < 5 * np.abs(e).max() * np.abs(Sth).max()
    t = S @ a
    sn = a @ t
    tau = np.linalg.norm(t - sn * a)
    assert s[9] == pytest.approx(sn, rel=1e-9)
    assert s[10] == pytest.approx(tau, rel=1e-9)
    util = max(sn / 5e6, tau / (20e6 + max(-sn, 0) * math.tan(math.radians(25))))
    assert s[11] == pytest.approx(util, rel=1e-9)
    # and the traction is that of C:eps on the plane (compressive, with shear)
    assert sn == pytest.approx(a @ Sth @ a, rel=1e-3) and sn < 0 and tau > 1e5
    assert s[6] >= s[7] >= s[8]
    lmp.close()


BAD = [
    (f"bond_coeff * {E_R} sigma_t 1e6", "needs both sigma_t"),
    (f"bond_coeff * {E_R} sigma_t 1e6 c 2e6", "needs the contact of its broken facets"),
    (f"bond_coeff * {E_R} kc 1e9", "only apply to a breakable bond type"),
    (f"bond_coeff * {E_R} sigma_t 1e6 c 2e6 kc 1e9 phi_r 95", "below 90 degrees"),
    (f"bond_coeff * {E_R} sigma_t -1 c 2e6 kc 1e9 phi_r 10", "must be a finite number >= 0"),
    (f"bond_coeff * {E_R} strength 3", "Unknown bond_coeff rbsn/aniso keyword strength"),
]


def assert_two_cubes_error(tmp_path, commands, message):
    """Two cube grains, then commands: a LAMMPS error whose message holds message."""
    (tmp_path / "two.data").write_text(cube_lattice(2, 1, 1, a=A))
    res = run_lammps(HEAD + ldemtest.READ_DATA.format(file="two.data") + "\n" + commands,
                     tmp_path)
    assert res.returncode != 0
    assert message in (res.error_message() or ""), res.output[-1500:]


@pytest.mark.parametrize("line,message", BAD)
def test_bad_fracture_input(tmp_path, line, message):
    assert_two_cubes_error(tmp_path, f"bond_style rbsn/aniso\n{line}\nrun 0\n", message)


BAD_COMMANDS = [
    ("fix f all nve/grain 1", "it takes no arguments"),
    ("compute c all rbsn/fracture 3", "it takes no arguments"),
    ("compute c all grain/timestep contacts some", "must be 'broken' or 'all', not some"),
    ("compute c all grain/timestep wobble 1", "Unknown compute grain/timestep keyword wobble"),
    ("dump d all grain/vtk 10 g.pvtu", "must contain '*'"),
    ("dump d all grain/vtk 10 g_*_%.pvtu", "remove '%'"),
    ("dump d all grain/vtk 10 g_*.pvtu colour yes", "Unknown dump grain/vtk keyword colour"),
    ("dump d all grain/vtk 10 g_*.pvtu stress nothere\nrun 0", "nothere is not a compute grain-stress"),
    ("dump d all grain/vtk 10 g_*.pvtu split nothere\nrun 0", "nothere is not a fix cleavage-split"),
]


@pytest.mark.parametrize("line,message", BAD_COMMANDS)
def test_bad_commands(tmp_path, line, message):
    """fix nve/grain, compute rbsn/fracture, compute grain/timestep, dump grain/vtk."""
    assert_two_cubes_error(tmp_path, f"bond_style rbsn/aniso\nbond_coeff * {E_R}\n{line}\n",
                           message)


@pytest.mark.parametrize("line", ["compute c all grain/timestep", "compute c all rbsn/fracture"])
def test_computes_need_their_bond_style(tmp_path, line):
    assert_two_cubes_error(tmp_path, f"bond_style zero\nbond_coeff *\n{line}\nrun 0\n",
                           "requires bond_style rbsn/aniso")


def test_bad_grain_stress_and_store_local(tmp_path):
    (tmp_path / "two.data").write_text(cube_lattice(2, 1, 1, a=A))
    base = HEAD + ldemtest.READ_DATA.format(file="two.data") + "\n"
    res = run_lammps(base + f"bond_style rbsn/aniso\nbond_coeff * {E_R}\n"
                     "compute gs all grain-stress cleavage 0 1e6 10\n", tmp_path)
    assert "must be positive" in (res.error_message() or ""), res.output[-1000:]
    res = run_lammps(base + "bond_style rbsn/aniso store/local brk 0\n", tmp_path)
    assert "must be positive" in (res.error_message() or ""), res.output[-1000:]


def test_contact_radius_gives_no_contact_at_the_start(tmp_path):
    """pair_style granular on the contact radius of atom_style grain (the largest sphere
    about the centroid inside the grain) finds no contact in a fresh specimen, bonded
    pairs excluded or not; with the radii doubled it finds many (the check can fail)."""
    ldemtest.run_voronoi(["--cylinder", 0.054, 0.135, "--grains", 1000, "--seed", 1,
                          "--lloyd", 10, "-o", "cyl.data"], tmp_path)
    counts_ = []
    for special, scale in (("lj 0 1 1 coul 0 1 1", 1.0), ("lj 1 1 1 coul 1 1 1", 1.0),
                           ("lj 1 1 1 coul 1 1 1", 2.0)):
        head = HEAD.replace("comm_modify cutoff 0.05", "comm_modify vel yes cutoff 0.03")
        head = head.replace("special_bonds lj 0 1 1 coul 0 1 1", f"special_bonds {special}")
        res = run_lammps(head + ldemtest.READ_DATA.format(file="cyl.data") + f"""
bond_style rbsn/aniso
bond_coeff * 68.3e9 {BREAK}
variable d atom 2*{scale}*radius
set group all diameter v_d
pair_style granular
pair_coeff * * hooke {KC} 0.0 tangential linear_history {KC} 0.0 0.3 damping viscoelastic
compute nc all contact/atom
compute tot all reduce sum c_nc
thermo_style custom step c_tot
run 0 post no
print "CONTACTS $(c_tot)"
""", tmp_path)
        assert res.returncode == 0, res.output[-2000:]
        counts_.append(float(res.output.split("CONTACTS ")[-1].split()[0]))
    assert counts_[0] == 0 and counts_[1] == 0
    assert counts_[2] > 1000


CACHE_INPUT = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
read_data g.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
bond_style rbsn/aniso
bond_coeff * 60e9 sigma_t 2e6 c 5e6 phi 20 kc 1e9 phi_r 18
fix fs all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3 axis 0 0 1 force {form}
fix 1 all nve/grain
fix v all viscous 200
velocity all create 3e17 1 loop geom
compute cf all rbsn/fracture
thermo_style custom step c_cf[3]
thermo 1
run 300
print "INCREMENTAL $(f_fs:%.17g)"
write_dump all custom a.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g
run 0
print "FRESH $(f_fs:%.17g)"
write_dump all custom b.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g
"""


@pytest.mark.parametrize("form,nprocs", [("average", 1), ("average", 2), ("compact", 1)])
def test_estimator_matrices_follow_the_ruptures(tmp_path, form, nprocs):
    """The least-squares forms keep each grain's M^-1 between steps and make it again only
    for the grains whose count of broken bonds changed.  After 300 steps with ruptures
    spread over the run, the forces and the fictitious energy of the last step (made with
    matrices updated rupture by rupture) equal those of a run 0 at the same positions
    (every matrix made afresh at its setup) to round-off; a matrix left with a broken
    bond in it changes the torques of its grain and its neighbours by percents."""
    ldemtest.run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 1,
                          "--quiet", "-o", "g.data"], tmp_path)
    r = run_lammps(CACHE_INPUT.format(form=form), tmp_path, nprocs=nprocs)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    rows = {}
    for m in re.finditer(r"^\s*(\d+)\s+(\d+)\s*$", r.log, re.M):
        rows.setdefault(int(m.group(1)), int(m.group(2)))
    broken = [rows[s] for s in range(301)]
    # ruptures at many steps of the run, none in its last step (else the run 0 would see
    # a bond set that the last step did not)
    assert broken[0] == 0 and broken[300] > 20
    assert len(set(broken)) > 10
    assert broken[299] == broken[300]
    e_inc = float(re.search(r"^INCREMENTAL (\S+)", r.log, re.M).group(1))
    e_new = float(re.search(r"^FRESH (\S+)", r.log, re.M).group(1))
    assert e_inc != 0.0
    assert abs(e_inc - e_new) <= 1e-9 * abs(e_new)
    a = np.loadtxt(tmp_path / "a.dump", skiprows=9)
    b = np.loadtxt(tmp_path / "b.dump", skiprows=9)
    assert np.array_equal(a[:, 0], b[:, 0])
    # the torques (fix viscous, which damps the run, acts on the forces with the velocity
    # of the half step in the run and of the full step in the run 0)
    scale = np.abs(b[:, 4:7]).max()
    assert np.abs(a[:, 4:7] - b[:, 4:7]).max() <= 1e-9 * scale
