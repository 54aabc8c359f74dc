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


def script(extra="", run="run 0"):
    return HEAD + ldemtest.READ_DATA.format(file="lat.data") + f"""
bond_style rbsn/aniso
bond_coeff * 1e10
fix load all point/load {P[0]} {P[1]} {P[2]} {F[0]} {F[1]} {F[2]}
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
])
def test_bad_input(tmp_path, line, message):
    (tmp_path / "lat.data").write_text(cube_lattice(3, 3, 2, a=A))
    res = run_lammps(HEAD + ldemtest.READ_DATA.format(file="lat.data") +
                     f"\nbond_style rbsn/aniso\nbond_coeff * 1e10\n{line}\nrun 0\n", tmp_path)
    assert res.returncode != 0
    assert message in (res.output or ""), res.output[-1500:]
