"""fix point/load: a force at a material point of a grain.

The grain that holds the point receives the force and the torque (p - x) x F; the point
turns with the grain (a rigid rotation of the specimen moves it and the torque with it);
with fix_modify energy yes an undamped run conserves the total energy (the torque is the
one that belongs to the work of the force on the point's displacement).  Bad input.
"""
import numpy as np
import pytest

import ldemtest
from ldemtest import cube_lattice, run_lammps

A = 0.01
HEAD = ldemtest.LATTICE_HEAD
# grain 14 of a 3 x 3 x 2 lattice is the centre of the top layer (centre at 1.5 a, 1.5 a,
# 1.5 a, top face at z = 2 a); the point is on its top face, off its centre
F = (200.0, -100.0, -1000.0)
P = (1.8 * A, 1.3 * A, 2.0 * A)


def script(extra="", run="run 0", line=None):
    line = line or f"fix load all point/load {P[0]} {P[1]} {P[2]} {F[0]} {F[1]} {F[2]}"
    return HEAD + ldemtest.READ_DATA.format(file="lat.data") + f"""
bond_style rbsn/aniso
bond_coeff * 1e10
{line}
{extra}
dump d all custom 1 f.dump id x y z fx fy fz tqx tqy tqz
dump_modify d sort id format float %.17g
thermo_style custom step f_load[1] f_load[2] f_load[3] f_load[4] f_load
thermo_modify format float %.17g
{run}
"""


def frame(path):
    blocks = open(path).read().split("ITEM: TIMESTEP\n")[1:]
    lines = blocks[-1].split("\n")
    n = int(lines[2])
    return np.array([[float(v) for v in l.split()] for l in lines[8:8 + n]])


def test_force_and_torque_on_the_grain_that_holds_the_point(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    res = run_lammps(script(), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    assert "grain 14 holds the point" in res.log
    fr = frame(tmp_path / "f.dump")
    g = fr[13]
    assert int(g[0]) == 14
    r = np.array(P) - g[1:4]
    assert np.allclose(g[4:7], F, rtol=1e-12, atol=0)
    assert np.allclose(g[7:10], np.cross(r, F), rtol=1e-12, atol=1e-12 * np.abs(F).max() * A)
    # no other grain is loaded (the lattice is at rest: the bonds carry no force yet)
    others = np.delete(fr, 13, axis=0)
    assert np.abs(others[:, 4:10]).max() == 0.0


def test_the_point_turns_with_the_grain(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    # choose the grain, then turn the whole lattice by 90 degrees about z through the origin
    res = run_lammps(script(run="run 0\ndisplace_atoms all rotate 0 0 0 0 0 1 90 units box\n"
                            "undump d\ndump d all custom 1 f.dump id x y z fx fy fz tqx tqy tqz\n"
                            "dump_modify d sort id format float %.17g\nrun 0"),
                     tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    fr = frame(tmp_path / "f.dump")
    g = fr[13]
    p_rot = np.array([-P[1], P[0], P[2]])
    r = p_rot - g[1:4]
    assert np.allclose(g[7:10], np.cross(r, F), rtol=1e-9, atol=1e-9 * np.abs(F).max() * A)
    # thermo: the point now, and its displacement along F
    rows = [l.split() for l in res.log.splitlines() if l.strip().startswith("0 ")]
    px, py, pz, u = map(float, rows[-1][1:5])
    assert np.allclose([px, py, pz], p_rot, rtol=0, atol=1e-12)
    assert abs(u - np.dot(p_rot - P, F) / np.linalg.norm(F)) < 1e-12


def test_undamped_run_conserves_energy_with_the_load(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    run = """fix 1 all nve/grain
fix_modify load energy yes
compute dt all grain/timestep
# ke is the translational part only: the grains' rotational energy 1/2 omega . L added
compute w all property/atom omegax omegay omegaz angmomx angmomy angmomz
variable er atom 0.5*(c_w[1]*c_w[4]+c_w[2]*c_w[5]+c_w[3]*c_w[6])
compute er all reduce sum v_er
thermo_style custom step ke c_er pe f_load
thermo_modify format float %.17g
thermo 100
run 0 post no
timestep $(0.3*c_dt)
run 3000"""
    res = run_lammps(script(run=run).replace("thermo_style custom step f_load[1] f_load[2] "
                                             "f_load[3] f_load[4] f_load\n", ""), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    text = res.log.split("run 3000")[-1]
    rows = np.array([[float(v) for v in l.split()] for l in text.splitlines()
                     if len(l.split()) == 5 and l.split()[0].isdigit()])
    ke, etot, w = rows[:, 1] + rows[:, 2], rows[:, 1] + rows[:, 2] + rows[:, 3], -rows[:, 4]
    # the load has done work (ke grows) and the total energy (incl. -F.(p - p0)) stays put
    assert w[-1] > 0 and ke.max() > 0.3 * w.max()
    assert np.abs(etot - etot[0]).max() < 1e-3 * w.max()


@pytest.mark.parametrize("line,message", [
    ("fix bad all point/load 1 0 0 0 0", "missing argument"),
    ("fix bad all point/load 1 0 0 0 0 1", "no grain of group all holds the point"),
    ("group one id 1\nfix bad one point/load 0.018 0.013 0.02 0 0 1", "no grain of group one holds"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 -1 radius 0", "radius must be > 0"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 -1 points 10", "points needs radius"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 0 radius 0.001", "needs a non-zero force"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 -1 radius", "missing argument"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 -1 width 1", "Unknown fix point/load keyword"),
    ("fix bad all point/load 0.015 0.015 0.02 0 0 -1 radius 0.02",
     "lies outside every grain of group all"),
])
def test_bad_input(tmp_path, line, message):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    res = run_lammps(HEAD + ldemtest.READ_DATA.format(file="lat.data") +
                     f"\nbond_style rbsn/aniso\nbond_coeff * 1e10\n{line}\nrun 0\n", tmp_path)
    assert res.returncode != 0
    assert message in (res.output or ""), res.output[-1500:]


# ----------------------------------------------------------------------------- the pad

def pad_script(line, extra="", run="run 0"):
    return script(extra, run, line)


def test_a_pad_inside_one_grain_is_the_point_load_at_its_centre(tmp_path):
    """The pad's points are centred on the pad's centre, so a pad that lies on one grain
    gives that grain exactly the force and the torque of the point load at the centre."""
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    c, Fz = (1.6 * A, 1.4 * A, 2.0 * A), (0.0, 0.0, -1000.0)
    res = run_lammps(pad_script(f"fix load all point/load {c[0]} {c[1]} {c[2]} 0 0 {Fz[2]} "
                                f"radius {0.3 * A} points 500"), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    assert "on 1 grains (ID:share) 14:1.0000" in res.log
    fr = frame(tmp_path / "f.dump")
    g = fr[13]
    assert np.allclose(g[4:7], Fz, rtol=1e-12, atol=0)
    assert np.allclose(g[7:10], np.cross(np.array(c) - g[1:4], Fz), rtol=1e-12,
                       atol=1e-12 * 1000 * A)
    assert np.abs(np.delete(fr, 13, axis=0)[:, 4:10]).max() == 0.0


def test_a_pad_over_four_grains_shares_the_force_by_area(tmp_path):
    """A pad over the corner of four top faces: each grain carries the pressure times the
    area of its face inside the disc, at the centroid of that area (both sampled here on a
    fine grid); the resultant of all shares acts on the pad's centre (no moment about it)."""
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    c, R, Fz = np.array([1.2 * A, 1.1 * A, 2.0 * A]), 0.5 * A, -1000.0
    res = run_lammps(pad_script(f"fix load all point/load {c[0]} {c[1]} {c[2]} 0 0 {Fz} "
                                f"radius {R} points 4096"), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    assert "on 4 grains" in res.log
    fr = frame(tmp_path / "f.dump")
    # the disc sampled on a 2000 x 2000 grid; top-layer grain (i, j) is ID 10 + i + 3 j
    s = np.linspace(-R, R, 2000)
    X, Y = np.meshgrid(c[0] + s, c[1] + s)
    ins = (X - c[0]) ** 2 + (Y - c[1]) ** 2 <= R * R
    X, Y = X[ins], Y[ins]
    moment = np.zeros(3)
    for i in (0, 1):
        for j in (0, 1):
            gid = 10 + i + 3 * j
            m = (X >= i * A) & (X < (i + 1) * A) & (Y >= j * A) & (Y < (j + 1) * A)
            frac, cx, cy = m.mean(), X[m].mean(), Y[m].mean()
            g = fr[gid - 1]
            assert abs(g[6] / Fz - frac) < 0.01, (gid, g[6] / Fz, frac)
            assert np.allclose(g[4:6], 0.0)
            # the torque is that of the share at the centroid of the grain's part of the pad
            arm = np.array([cx, cy, 2 * A]) - g[1:4]
            assert np.allclose(g[7:10], np.cross(arm, g[4:7]), rtol=0, atol=0.01 * abs(Fz) * A * frac)
            moment += np.cross(g[1:4] - c, g[4:7]) + g[7:10]
    assert abs(fr[:, 6].sum() - Fz) < 1e-9
    assert np.abs(moment).max() < 1e-10 * abs(Fz) * A
    # thermo: the centre of pressure is the pad's centre at rest
    rows = [l.split() for l in res.log.splitlines() if l.strip().startswith("0 ")]
    assert np.allclose([float(v) for v in rows[-1][1:4]], c, rtol=0, atol=1e-12 * A)


def test_the_pad_on_two_ranks(tmp_path):
    """The grains under the pad lie on both ranks (the lattice splits at y = 1.5 a): the
    same shares, forces and torques as on one rank, and the same centre of pressure."""
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    line = f"fix load all point/load {1.2 * A} {1.1 * A} {2 * A} 0 0 -1000 radius {0.5 * A}"
    res1 = run_lammps(pad_script(line), tmp_path)
    assert res1.returncode == 0, res1.output[-2000:]
    one = frame(tmp_path / "f.dump")
    res2 = run_lammps(pad_script(line), tmp_path, nprocs=2)
    assert res2.returncode == 0, res2.output[-2000:]
    assert "1 by 2 by 1 MPI processor grid" in res2.log
    assert np.allclose(frame(tmp_path / "f.dump"), one, rtol=1e-14, atol=1e-14 * 1000 * A)
    pick = lambda log: [l for l in log.splitlines() if "a pad of radius" in l]
    assert pick(res1.log) == pick(res2.log)


def test_the_pad_survives_a_restart(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    line = f"fix load all point/load {1.2 * A} {1.1 * A} {2 * A} 0 0 -1000 radius {0.5 * A}"
    res = run_lammps(pad_script(line, run="run 0\nwrite_restart pad.restart"), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    first = frame(tmp_path / "f.dump")
    again = """read_restart pad.restart
bond_style rbsn/aniso
bond_coeff * 1e10
{line}
dump d all custom 1 f2.dump id x y z fx fy fz tqx tqy tqz
dump_modify d sort id format float %.17g
run 0
"""
    res = run_lammps(again.format(line=line), tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    assert "a pad of radius" not in res.log     # the grains come from the restart file
    assert np.array_equal(frame(tmp_path / "f2.dump"), first)
    res = run_lammps(again.format(line=line.replace("radius", "points 100 radius")), tmp_path)
    assert res.returncode != 0 and "re-specify it as it was written" in res.output
