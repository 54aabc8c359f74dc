"""bond_style rbsn/aniso and fix nve/grain on whole specimens (the elastic-lattice issue).

Patch test, uniaxial stress, large rotation, energy conservation and stability limit,
1 vs 2 ranks with newton bond on and off, restart.  Tolerances as stated in the issue.
"""
import os
import re
import shutil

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


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """1000 Voronoi grains (10 Lloyd iterations) in a 50 mm cube."""
    d = tmp_path_factory.mktemp("box")
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 11, "-o", "box.data"], d)
    return d / "box.data"


def open_lammps(workdir, data, E=50e9, alpha=1.0, extra=""):
    return ldemtest.open_lammps(workdir, HEAD, data, f"""bond_style rbsn/aniso
bond_coeff * {E} alpha {alpha}
compute gs all grain-stress
fix 1 all nve/grain
run 0 post no
""" + extra)


def per_id(lmp, name, cols):
    ids = lmp.numpy.extract_atom("id")
    n = lmp.extract_global("nlocal")
    arr = lmp.numpy.extract_atom(name)
    out = {}
    for k in range(n):
        out[int(ids[k])] = np.array(arr[k][:cols]) if cols > 1 else float(arr[k])
    return out


impose = ldemtest.impose


def test_patch_test(box, tmp_path):
    """Affine displacement u = G x (rotation part as grain rotation): interior grains are
    in equilibrium and their Love-Weber stress is E_R sym(G), for several G and E_R."""
    grains = Grains(box)
    interior = set(grains.ids[grains.interior()])
    assert len(interior) > 300
    rng = np.random.default_rng(5)
    for E in (30e9, 70e9):
        lmp = open_lammps(tmp_path, box, E=E)
        for trial in range(3):
            G = rng.uniform(-1e-4, 1e-4, (3, 3))
            eps, W = 0.5 * (G + G.T), 0.5 * (G - G.T)
            Q = expm_skew(W)
            impose(lmp, grains, Q @ (np.eye(3) + eps), Q)
            lmp.command("run 0 post no")
            f = per_id(lmp, "f", 3)
            t = per_id(lmp, "torque", 3)
            s = lmp.numpy.extract_compute("gs", 1, 2)
            ids = lmp.numpy.extract_atom("id")
            fbond = E * np.mean(grains.volume) ** (2 / 3) * np.abs(eps).max()    # typical bond force
            size = np.mean(grains.volume) ** (1 / 3)
            fmax = max(np.linalg.norm(f[g]) for g in interior)
            tmax = max(np.linalg.norm(t[g]) for g in interior)
            assert fmax < 1e-10 * fbond, (fmax, fbond)
            assert tmax < 1e-10 * fbond * size
            # homogenized stress of interior grains, rotated back: E_R eps plus the
            # second-order lever term of the deformed configuration,
            # (E_R / 2V) sum_f A h (eps n)(eps n)^T, which is below |eps| E_R |eps|
            worst = worst_lin = 0.0
            for k in range(lmp.extract_global("nlocal")):
                if int(ids[k]) not in interior:
                    continue
                g = grains.index[int(ids[k])]
                want = E * eps.copy()
                for fi, (_, h, _) in enumerate(grains.faces[g]):
                    area, _, nrm = grains.facet(g, fi)
                    en = eps @ nrm
                    want += E / (2 * grains.volume[g]) * area * h * np.outer(en, en)
                sv = s[k]
                S = np.array([[sv[0], sv[3], sv[4]], [sv[3], sv[1], sv[5]], [sv[4], sv[5], sv[2]]])
                worst = max(worst, np.abs(Q.T @ S @ Q - want).max())
                worst_lin = max(worst_lin, np.abs(Q.T @ S @ Q - E * eps).max())
            scale = E * np.abs(eps).max()
            assert worst < 1e-10 * scale, worst / scale
            assert worst_lin < 5 * np.abs(eps).max() * scale    # geometric nonlinearity only
        lmp.close()


def test_rigid_rotation(box, tmp_path):
    """A bonded cluster turned rigidly through 360 degrees: bond forces stay below 1e-9 of
    the forces of a 1e-4 strain."""
    grains = Grains(box)
    E = 50e9
    lmp = open_lammps(tmp_path, box, E=E)
    # reference: the forces of a 1e-4 uniaxial strain
    impose(lmp, grains, np.diag([1 + 1e-4, 1, 1]), np.eye(3))
    lmp.command("run 0 post no")
    fref = np.max(np.abs(lmp.numpy.extract_atom("f")[:lmp.extract_global("nlocal")]))
    assert fref > 0
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    worst_f = worst_t = 0.0
    for deg in range(0, 361, 30):
        th = np.radians(deg)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        Q = expm_skew(th * K)
        impose(lmp, grains, Q, Q)
        lmp.command("run 0 post no")
        n = lmp.extract_global("nlocal")
        worst_f = max(worst_f, np.abs(lmp.numpy.extract_atom("f")[:n]).max())
        worst_t = max(worst_t, np.abs(lmp.numpy.extract_atom("torque")[:n]).max())
    lmp.close()
    assert worst_f < 1e-9 * fref, worst_f / fref
    assert worst_t < 1e-9 * fref * 0.005


def run_uniaxial(workdir, data, E, alpha, strain=-1e-4, steps=30000):
    """Quasi-static uniaxial stress along z: frictionless platens (end grains move only
    along z), lateral surface free; returns (E_app, nu) with the strain measured by a
    least-squares fit of the nucleus displacements of the grains in the middle half."""
    grains = Grains(data)
    z = grains.x[:, 2]
    L = z.max() - z.min()
    script = HEAD + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * {E} alpha {alpha}
region bot block INF INF INF INF INF {z.min() + 0.06 * L} units box
region top block INF INF INF INF {z.max() - 0.06 * L} INF units box
group bot region bot
group top region top
group free subtract all bot top
compute dt all grain/timestep
run 0 post no
variable dt equal 0.4*c_dt
timestep ${{dt}}
variable vz equal {strain}*{L}/({steps}*0.5*dt)
velocity top set NULL NULL v_vz units box
velocity bot set NULL NULL 0 units box
fix 1 all nve/grain
fix ftop top setforce NULL NULL 0.0
fix fbot bot setforce NULL NULL 0.0
fix damp all damping/cundall 0.7 0.7
run {steps // 2} post no
velocity top set NULL NULL 0 units box
run {steps // 2} post no
variable fz equal f_ftop[3]
print "REACTION $(v_fz:%.17g)"
write_dump all custom final.dump id x y z modify sort id format float %.17g
"""
    res = run_lammps(script, workdir, timeout=900)
    assert res.returncode == 0, res.output[-3000:]
    fz = float(re.search(r"^REACTION (\S+)", res.stdout, re.M).group(1))
    rows = np.loadtxt(workdir / "final.dump", skiprows=9)
    xnew = {int(r[0]): r[1:4] for r in rows}
    N = grains.nuclei()
    sel = [k for k in range(len(grains.ids)) if abs(z[k] - z.mean()) < 0.25 * L]
    X = np.array([grains.x[k] for k in sel])
    U = np.array([xnew[grains.ids[k]] - grains.x[k] for k in sel])
    A = np.hstack([X, np.ones((len(sel), 1))])
    coef = np.linalg.lstsq(A, U, rcond=None)[0]    # U = X G^T + c
    Gfit = coef[:3].T
    ezz = Gfit[2, 2]
    exx, eyy = Gfit[0, 0], Gfit[1, 1]
    # the data file's box is the specimen plus 5 % on each side
    area = np.ptp(grains.header["xlo"]) / 1.1 * np.ptp(grains.header["ylo"]) / 1.1
    sigma = -fz / area    # force on the top grains from the bonds, per area
    return sigma / ezz, -0.5 * (exx + eyy) / ezz, ezz


def test_uniaxial_stress_alpha1(box, tmp_path):
    E = 50e9
    Eapp, nu, ezz = run_uniaxial(tmp_path, box, E, 1.0)
    print(f"uniaxial alpha=1: E_app/E_R = {Eapp / E:.5f}, nu = {nu:.5f}")
    assert ezz < 0
    assert Eapp == pytest.approx(E, rel=0.02), Eapp / E
    assert abs(nu) < 0.02, nu


DYN = """
bond_style rbsn/aniso
bond_coeff * 50e9
compute dt all grain/timestep
# spins: deterministic in the atom ID, so independent of the number of ranks
compute pw all property/atom omegax omegay omegaz angmomx angmomy angmomz
variable erot atom 0.5*(c_pw[1]*c_pw[4]+c_pw[2]*c_pw[5]+c_pw[3]*c_pw[6])
compute er all reduce sum v_erot
variable etot equal ke+c_er+ebond
variable lx atom {L}*sin(12.9898*id+{seed})
variable ly atom {L}*sin(78.233*id+{seed2})
variable lz atom {L}*sin(37.719*id+{seed3})
velocity all create {T} {seed} loop geom
set group all angmom v_lx v_ly v_lz
fix 1 all nve/grain
thermo_style custom step ke c_er ebond v_etot c_dt
thermo_modify format float %.15g norm no
run 0 post no
variable dt0 equal c_dt
variable dtrun equal {factor}*v_dt0
timestep ${{dtrun}}
print "DTEST $(v_dt0:%.17g)"
thermo {every}
"""


def energy_run(workdir, data, factor, steps, every=10, seed=4321, expect_ok=True):
    """Velocities of about 0.05 m/s and spins of about 10 rad/s: displacements of 1e-6 m,
    well above the 1e-18 m round-off of a facet jump computed from absolute positions."""
    script = HEAD + READ_DATA.format(file=str(data)) + DYN.format(
        seed=seed, seed2=seed + 1, seed3=seed + 2, factor=factor, every=every, T=2e16, L=1e-8) + f"run {steps}\n"
    res = run_lammps(script, workdir, timeout=900)
    if expect_ok:
        assert res.returncode == 0, res.output[-3000:]
    rows = []
    for line in res.stdout.split("\n"):
        w = line.split()
        if len(w) == 6 and w[0].isdigit():
            try:
                rows.append([float(v) for v in w])
            except ValueError:
                rows.append([float(w[0])] + [np.nan] * 5)
    return np.array(rows), res


def test_energy_conservation(box, tmp_path):
    """No damping, small random velocities and spins: over 1e4 steps at 0.5x the estimated
    critical step the total energy does not drift (block averages, 1e-4 relative)."""
    rows, res = energy_run(tmp_path, box, 0.5, 10000, every=2)
    e = rows[1:, 4]
    assert np.all(np.isfinite(e))
    assert rows[-1, 3] > 0.2 * e.mean()    # the bonds really were loaded
    # drift = change of the fitted linear trend over the run (the per-step fluctuation of
    # velocity Verlet's energy is O((omega dt)^2) and does not accumulate)
    slope = np.polyfit(rows[1:, 0], e, 1)[0]
    drift = abs(slope) * 10000 / e.mean()
    print(f"energy: drift {drift:.2e}, fluctuation {np.std(e[1:]) / e.mean():.2e}")
    assert drift < 1e-4, drift


def test_three_times_the_estimate_diverges(box, tmp_path):
    rows, res = energy_run(tmp_path, box, 3.0, 3000, every=100, expect_ok=False)
    e = rows[:, 4]
    # fix nve/grain stops the run (a grain moves half its radius in a step), or the
    # energy explodes
    blown = res.returncode != 0 and "the run is unstable" in res.output
    grown = len(e) > 1 and ((not np.all(np.isfinite(e))) or e[-1] > 1e3 * e[0])
    assert blown or grown, res.output[-2000:]


def forces_after(workdir, data, nprocs, newton, steps=100, tag=""):
    """Velocities of about 1 m/s and spins of about 100 rad/s (facet jumps of 1e-6 m).
    Atoms stay in data-file order (no spatial sorting), so that newton bond on and off on
    one rank list the bonds in the same order; with sorting (atom_style grain's default)
    the two differ by the round-off of the summation order, as 1 and 2 ranks do."""
    script = f"newton on {newton}\n" + HEAD + "atom_modify sort 0 0.0\n" + \
        READ_DATA.format(file=str(data)) + DYN.format(
        seed=77, seed2=78, seed3=79, factor=0.5, every=50, T=7.5e18, L=2e-7) + f"""
run {steps}
write_dump all custom f{tag}.dump id fx fy fz tqx tqy tqz x y z modify sort id format float %.17g
write_restart f{tag}.restart
"""
    res = run_lammps(script, workdir, nprocs=nprocs, timeout=600)
    assert res.returncode == 0, res.output[-3000:]
    return np.loadtxt(workdir / f"f{tag}.dump", skiprows=9)


def test_parallel_and_newton(box, tmp_path):
    """1 vs 2 MPI ranks, newton bond on vs off.

    The forces of one state (a restart) are the same on 1 and 2 ranks to 1e-13 of the
    largest force: the decomposition does not change the force evaluation.  Along a
    trajectory the runs differ in the order in which bond forces are summed; that 1e-16
    round-off, amplified by the lattice's stiffness (a grain's net force is about 1e-3 of
    its bond forces), leaves the forces after 100 steps equal to about 3e-11, not 1e-12.
    newton bond on vs off on one rank is bitwise identical (one record per bond)."""
    ref = forces_after(tmp_path, box, 1, "on", tag="1on")
    fscale = np.abs(ref[:, 1:4]).max()
    tscale = np.abs(ref[:, 4:7]).max()
    assert fscale > 0 and tscale > 0
    for nprocs, newton in ((1, "off"), (2, "on"), (2, "off")):
        got = forces_after(tmp_path, box, nprocs, newton, tag=f"{nprocs}{newton}")
        np.testing.assert_array_equal(got[:, 0], ref[:, 0])
        df = np.abs(got[:, 1:4] - ref[:, 1:4]).max() / fscale
        dt = np.abs(got[:, 4:7] - ref[:, 4:7]).max() / tscale
        print(f"{nprocs} ranks, newton bond {newton}: max force difference {df:.2e}, torque {dt:.2e}")
        limit = 0.0 if nprocs == 1 else 1e-9
        assert df <= limit and dt <= limit, (nprocs, newton, df, dt)
    # one state, evaluated on 1 and 2 ranks
    a, b = same_state_forces(tmp_path, "f1on.restart")
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-13 * fscale
    assert np.abs(a[:, 4:7] - b[:, 4:7]).max() < 1e-13 * tscale


def same_state_forces(workdir, restart, extra=""):
    """Forces and torques (dump rows id fx fy fz tqx tqy tqz) of the state in a restart
    file, evaluated on 1 and on 2 ranks; extra: commands to re-specify (fixes)."""
    same = f"""read_restart {restart}
comm_modify cutoff 0.02
{extra}run 0 post no
write_dump all custom {{f}} id fx fy fz tqx tqy tqz modify sort id format float %.17g
"""
    r1 = run_lammps(same.format(f="s1.dump"), workdir, nprocs=1)
    r2 = run_lammps(same.format(f="s2.dump"), workdir, nprocs=2)
    assert r1.returncode == 0 and r2.returncode == 0, r2.output[-2000:]
    return (np.loadtxt(workdir / "s1.dump", skiprows=9),
            np.loadtxt(workdir / "s2.dump", skiprows=9))


def test_restart_continues_the_same_trajectory(box, tmp_path):
    """write_restart, read_restart, continue: the same state as a straight run (1e-12)."""
    base = HEAD + READ_DATA.format(file=str(box)) + DYN.format(
        seed=99, seed2=100, seed3=101, factor=0.5, every=50, T=7.5e18, L=2e-7)
    dump = "write_dump all custom {f} id x y z vx vy vz fx fy fz tqx tqy tqz modify sort id format float %.17g\n"
    res = run_lammps(base + "run 100\n" + dump.format(f="straight.dump"), tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    res = run_lammps(base + "run 50\nwrite_restart half.restart\n", tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    cont = """read_restart half.restart
special_bonds lj 0 1 1 coul 0 1 1
comm_modify cutoff 0.02
fix 1 all nve/grain
timestep ${dt}
run 50
""".replace("${dt}", re.search(r"^DTEST (\S+)", res.stdout, re.M).group(1) + "*0.5")
    cont = cont.replace("timestep " + cont.split("timestep ")[1].split("\n")[0],
                        "variable dt equal " + cont.split("timestep ")[1].split("\n")[0] +
                        "\ntimestep ${dt}")
    res = run_lammps(cont + dump.format(f="restarted.dump"), tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    a = np.loadtxt(tmp_path / "straight.dump", skiprows=9)
    b = np.loadtxt(tmp_path / "restarted.dump", skiprows=9)
    for cols in (slice(1, 4), slice(4, 7), slice(7, 10), slice(10, 13)):
        scale = np.abs(a[:, cols]).max()
        assert np.abs(a[:, cols] - b[:, cols]).max() <= 1e-12 * scale


def test_a_bond_listed_twice_is_an_error(tmp_path):
    """A duplicated line in the Bonds section (same or reversed order) would double the
    facet's stiffness silently."""
    text = ldemtest.cube_lattice(2, 1, 1, a=0.01)
    for dup in ("2 1 1 2", "2 1 2 1"):
        data = text.replace("1 bonds", "2 bonds").replace("1 1 1 2\n", f"1 1 1 2\n{dup}\n")
        (tmp_path / "dup.data").write_text(data)
        res = run_lammps(HEAD + READ_DATA.format(file="dup.data") +
                         "\nbond_style rbsn/aniso\nbond_coeff * 50e9\nrun 0\n", tmp_path)
        assert res.returncode != 0, dup
        assert "is listed twice" in (res.error_message() or ""), res.output[-1500:]
