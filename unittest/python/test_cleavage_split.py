"""fix cleavage-split inside LAMMPS: grains that split along their cleavage plane.

A column of three cube grains loaded through its end grains: the middle grain splits when
the traction on its cleavage plane meets the criterion (tension cut-off; Mohr-Coulomb under
compression) and not when its plane carries no traction.  A cube lattice under an affine
strain: a split changes no force on any other grain and conserves momentum, angular
momentum and kinetic energy, with newton bond on and off and on 2 ranks with the split
grain's neighbours on the other rank.  Restart after a split.  Bad input.
"""
import math
import re

import numpy as np
import pytest

import ldemtest
from ldemtest import cube_lattice, run_lammps

A = 0.01                      # cube edge (m)
E_R = 1e10
SIG_T, COH, PHI = 2e6, 1e6, 20.0    # cleavage strengths of the tests
BONDS = f"bond_coeff * {E_R} sigma_t 1e12 c 1e12 phi 20 kc 1e9 phi_r 18"   # bonds never break


def head(newton="on"):
    return f"""units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.05
special_bonds lj 0 1 1 coul 0 1 1
newton {newton} {newton}
"""


READ = ldemtest.READ_DATA + " extra/bond/per/atom 8 extra/special/per/atom 8"


def column_run(tmp_path, axis, vz, fixargs=f"{SIG_T} {COH} {PHI}", steps=30000):
    """Three cubes along z; the bottom one held, the top one moved at vz; the middle one
    free (damped) with its cleavage normal `axis`.  Returns the per-step table
    (step, stress on the top grain [Pa, tension +], tension splits, shear splits)."""
    (tmp_path / "col.data").write_text(cube_lattice(1, 1, 3, a=A, axes={2: axis}))
    script = head() + READ.format(file="col.data") + f"""
bond_style rbsn/aniso
{BONDS}
group bot id 1
group top id 3
group mid id 2
fix split mid cleavage-split {fixargs} every 1
compute dt all grain/timestep
thermo_style custom step c_dt
run 0 post no
timestep $(0.3*c_dt)
fix hold bot nve/noforce
fix pull top nve/noforce
fix move mid nve/grain
fix damp mid damping/cundall 0.7 0.7
velocity top set 0 0 {vz} units box
variable s equal -fz[3]/{A * A}
fix out all print 10 "$(step) $(v_s:%.10e) $(f_split[1]) $(f_split[2])" file col.txt screen no
thermo 5000
thermo_style custom step v_s f_split[1] f_split[2] atoms bonds
run {steps}
"""
    res = run_lammps(script, tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    rows = np.loadtxt(tmp_path / "col.txt")
    return rows, res


def stress_at_split(rows):
    """The stress at the last output before the first split, and the split mode."""
    k = int(np.nonzero(rows[:, 2] + rows[:, 3] > 0)[0][0])
    return rows[k - 1, 1], ("tension" if rows[k, 2] > 0 else "shear")


def test_pulled_normal_to_its_plane_splits_at_the_tensile_strength(tmp_path):
    # pulling the top grain: the middle grain carries sigma_zz = F/A; its plane is z
    rows, _ = column_run(tmp_path, (0, 0, 1), vz=2e-4)
    s, mode = stress_at_split(rows)
    assert mode == "tension"
    # output every 10 steps: the split comes within 10 steps' stress increase of sigma_t
    assert abs(s - SIG_T) < 0.01 * SIG_T, (s, SIG_T)
    assert rows[-1, 2] == 1 and rows[-1, 3] == 0


def test_sheared_under_compression_splits_at_mohr_coulomb(tmp_path):
    # compression sigma along z, plane normal at 45 degrees: sigma_n = -sigma/2, tau = sigma/2;
    # tau = c + sigma_n tan(phi) gives sigma = 2c / (1 - tan(phi))
    rows, _ = column_run(tmp_path, (math.sqrt(0.5), 0, math.sqrt(0.5)), vz=-2e-4)
    s, mode = stress_at_split(rows)
    sigma = 2 * COH / (1 - math.tan(math.radians(PHI)))
    assert mode == "shear"
    assert abs(-s - sigma) < 0.01 * sigma, (-s, sigma)
    # a criterion without the friction term would split at 2c: 36 % lower
    assert -s > 1.2 * 2 * COH


def test_a_plane_without_traction_does_not_split(tmp_path):
    # compression along z, plane normal along x: no traction on the plane
    rows, _ = column_run(tmp_path, (1, 0, 0), vz=-1e-3, steps=30000)
    assert -rows[-1, 1] > 10 * COH           # loaded far beyond the cleavage strengths
    assert rows[-1, 2] == 0 and rows[-1, 3] == 0


# ---------------------------------------------------------------------------
# a split changes nothing outside the split grain

def lattice_split_script(newton, nprocs):
    """4 x 3 x 3 cubes, an affine strain, grain 18 (interior, x = 1.5 a) given a velocity
    and spin and split at once; forces and velocities dumped before (step 1) and after the
    split (step 2).  No integrator: nothing moves."""
    proc = "processors 2 1 1\n" if nprocs == 2 else ""
    return head(newton) + proc + READ.format(file="lat.data") + f"""
bond_style rbsn/aniso
{BONDS}
group centre id 18
run 0 post no
variable dx atom 1e-4*x+2e-5*y
variable dz atom -3e-5*z+1e-5*x
displace_atoms all move v_dx 0 v_dz units box
set atom 18 vx 0.3 vy -0.2 vz 0.1 angmom 2e-8 -1e-8 3e-8
set atom 5 vx -0.1 angmom 1e-8 0 0
fix split centre cleavage-split 1e3 1e3 0 every 1
compute own all property/atom proc
dump d all custom 1 f.dump id mass x y z vx vy vz fx fy fz tqx tqy tqz &
     omegax omegay omegaz angmomx angmomy angmomz c_own
dump_modify d sort id format float %.17g
thermo_style custom step atoms bonds f_split[1] f_split[2]
thermo 1
run 2
"""


def read_dump(path):
    frames = {}
    for block in open(path).read().split("ITEM: TIMESTEP\n")[1:]:
        lines = block.split("\n")
        n = int(lines[2])
        frames[int(lines[0])] = np.array([[float(v) for v in l.split()] for l in lines[8:8 + n]])
    return frames


def invariants(fr):
    m, x, v, w, L = fr[:, 1], fr[:, 2:5], fr[:, 5:8], fr[:, 14:17], fr[:, 17:20]
    P = (m[:, None] * v).sum(0)
    J = (np.cross(x, m[:, None] * v) + L).sum(0)
    K = 0.5 * (m * (v * v).sum(1)).sum() + 0.5 * (w * L).sum()
    return P, J, K


@pytest.mark.parametrize("newton,nprocs", [("on", 1), ("off", 1), ("on", 2), ("off", 2)])
def test_a_split_changes_no_neighbour_force_and_conserves_momentum(tmp_path, newton, nprocs):
    (tmp_path / "lat.data").write_text(cube_lattice(4, 3, 3, a=A, axis=(0.6, 0.0, 0.8)))
    res = run_lammps(lattice_split_script(newton, nprocs), tmp_path, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    fr = read_dump(tmp_path / "f.dump")
    before, after = fr[1], fr[2]
    assert len(before) == 36 and len(after) == 37
    b = {int(r[0]): r for r in before}
    a = {int(r[0]): r for r in after}
    if nprocs == 2:
        # the split grain's +x neighbour (grain 19) lives on the other rank
        assert b[18][20] != b[19][20]
    fscale = np.abs(before[:, 8:11]).max()
    tscale = np.abs(before[:, 11:14]).max()
    for gid in b:
        if gid == 18:
            continue
        assert np.abs(a[gid][8:11] - b[gid][8:11]).max() < 1e-9 * fscale, gid
        assert np.abs(a[gid][11:14] - b[gid][11:14]).max() < 1e-9 * tscale, gid
    # the two children carry the parent's force and torque (the cleavage contact is internal)
    p, c1, c2 = b[18], a[18], a[37]
    assert abs(c1[1] + c2[1] - p[1]) < 1e-14 * p[1]
    assert np.abs(c1[8:11] + c2[8:11] - p[8:11]).max() < 1e-9 * fscale
    x0 = p[2:5]
    tq = (c1[11:14] + c2[11:14] + np.cross(c1[2:5] - x0, c1[8:11]) +
          np.cross(c2[2:5] - x0, c2[8:11]))
    assert np.abs(tq - p[11:14]).max() < 1e-6 * tscale
    # momentum, angular momentum and kinetic energy
    P0, J0, K0 = invariants(before)
    P1, J1, K1 = invariants(after)
    assert np.abs(P1 - P0).max() < 1e-12 * np.abs(P0).max()
    assert np.abs(J1 - J0).max() < 1e-12 * np.abs(J0).max()
    assert abs(K1 - K0) < 1e-12 * K0
    # the children turn with the parent and move with its rigid motion
    w = p[14:17]
    for c in (c1, c2):
        assert np.allclose(c[14:17], w, rtol=0, atol=1e-12 * np.abs(w).max())
        assert np.allclose(c[5:8], p[5:8] + np.cross(w, c[2:5] - x0), rtol=0, atol=1e-12)


def test_restart_after_a_split_continues_with_the_same_forces(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(4, 3, 3, a=A, axis=(0.6, 0.0, 0.8)))
    script = lattice_split_script("on", 1).replace("run 2\n", "run 2\nwrite_restart split.restart\n")
    res = run_lammps(script, tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    res = run_lammps(f"""read_restart split.restart
comm_modify cutoff 0.05
{BONDS}
fix split centre cleavage-split 1e3 1e3 0 every 1
dump d all custom 1 r.dump id mass x y z vx vy vz fx fy fz tqx tqy tqz
dump_modify d sort id format float %.17g
thermo_style custom step atoms bonds f_split[1] f_split[2] f_split[4]
run 0
""", tmp_path, name="in.restart")
    assert res.returncode == 0, res.output[-3000:]
    a = read_dump(tmp_path / "f.dump")[2]
    r = list(read_dump(tmp_path / "r.dump").values())[0]
    assert len(r) == 37
    assert np.abs(r[:, 8:14] - a[:, 8:14]).max() < 1e-12 * np.abs(a[:, 8:14]).max()
    # the counters come back from the restart file: atoms, bonds, 1 split in tension
    assert re.search(r"^\s*2\s+37\s+\d+\s+1\s+0\s+0\s*$", res.log, re.M), res.log[-2000:]


@pytest.mark.parametrize("newton,nprocs,balance", [("on", 1, ""), ("off", 2, ""),
                                                    ("on", 2, "balance 1.0 x 0.2\n")])
def test_write_data_after_a_split_continues_with_the_same_forces(tmp_path, newton, nprocs,
                                                                  balance):
    """write_data after a split (a broken cleavage facet, two cut facets, a strained
    lattice), then read_data of that file: the same forces and torques at the first step
    of the new run.  On 2 ranks, and with the grains moved to other ranks by balance
    between read_data and the run (the records travel round the ranks)."""
    (tmp_path / "lat.data").write_text(cube_lattice(4, 3, 3, a=A, axis=(0.6, 0.0, 0.8)))
    script = lattice_split_script(newton, nprocs).replace("run 2\n", "run 2\nwrite_data split.data\n")
    res = run_lammps(script, tmp_path, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    text = (tmp_path / "split.data").read_text()
    assert "Bond Records" in text and max(len(l) for l in text.splitlines()) < 255
    proc = "processors 2 1 1\n" if nprocs == 2 else ""
    # the data file has Bond Coeffs: the bond style comes before read_data
    res = run_lammps(head(newton) + proc + "bond_style rbsn/aniso\n" +
                     READ.format(file="split.data") + f"""
{balance}{BONDS}
group centre id 18
fix split centre cleavage-split 1e3 1e3 0 every 1
compute own all property/atom proc
dump d all custom 1 r.dump id mass x y z vx vy vz fx fy fz tqx tqy tqz c_own
dump_modify d sort id format float %.17g
thermo_style custom step atoms bonds f_split[1]
run 0
""", tmp_path, nprocs=nprocs, name="in.reread")
    assert res.returncode == 0, res.output[-3000:]
    a = read_dump(tmp_path / "f.dump")[2]
    r = list(read_dump(tmp_path / "r.dump").values())[0]
    assert len(r) == 37
    scale = np.abs(a[:, 8:14]).max()
    assert np.abs(r[:, 8:14] - a[:, 8:14]).max() < 1e-12 * scale
    if balance:
        # the run started with grains on other ranks than read_data put them on
        assert (r[:, 14] != a[:, 20]).any()
    # a read_data without the records keyword stops at the header line (LAMMPS' own
    # error) instead of starting the bonds unstrained and the contact unloaded
    res = run_lammps(head(newton) + "bond_style rbsn/aniso\n" + READ.format(file="split.data").replace(
        ' fix LDEM_GRAINS records "Bond Records"', "") + "\n", tmp_path, name="in.norec")
    assert "bond records" in (res.error_message() or ""), res.output[-1500:]


# ---------------------------------------------------------------------------
# bad input

BAD = [
    ("fix s all cleavage-split -1 1e6 0", "must be positive"),
    ("fix s all cleavage-split 1e6 1e6", "missing argument"),
    ("fix s all cleavage-split 1e6 1e6 95", "friction angle"),
    ("fix s all cleavage-split 1e6 1e6 0 every 0", "every must be positive"),
    ("fix s all cleavage-split 1e6 1e6 0 bondtype 3", "is not a bond type"),
    ("fix s all cleavage-split 1e6 1e6 0 generations 0", "generations must be >= 1"),
    ("fix s all cleavage-split 1e6 1e6 0 splitting yes", "Unknown fix cleavage-split keyword"),
    ("fix s all cleavage-split 1e6 1e6 0\nfix t all cleavage-split 1e6 1e6 0",
     "second cleavage-split fix"),
]


@pytest.mark.parametrize("line,message", BAD)
def test_bad_input(tmp_path, line, message):
    (tmp_path / "lat.data").write_text(cube_lattice(2, 1, 1, a=A))
    res = run_lammps(head() + READ.format(file="lat.data") +
                     f"\nbond_style rbsn/aniso\n{BONDS}\n{line}\nrun 0\n", tmp_path)
    assert res.returncode != 0
    assert message in (res.output or ""), res.output[-1500:]


def test_unbreakable_contact_type_and_special_weights_are_errors(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(2, 1, 1, a=A))
    base = head() + READ.format(file="lat.data") + "\nbond_style rbsn/aniso\n"
    res = run_lammps(base + f"bond_coeff * {E_R}\nfix s all cleavage-split 1e6 1e6 0\nrun 0\n",
                     tmp_path)
    assert "must be breakable" in (res.error_message() or ""), res.output[-1500:]
    res = run_lammps(base + f"{BONDS}\nspecial_bonds lj 0 0 1\n"
                     "fix s all cleavage-split 1e6 1e6 0\nrun 0\n", tmp_path)
    assert "1-3 and 1-4 weights of 1" in (res.error_message() or ""), res.output[-1500:]


def test_too_few_bond_slots_names_extra_bond_per_atom(tmp_path):
    # no extra bond slots: the cut facets of a split need more than the data file has
    (tmp_path / "lat.data").write_text(cube_lattice(4, 3, 3, a=A, axis=(0.6, 0.0, 0.8)))
    script = lattice_split_script("off", 1).replace(
        " extra/bond/per/atom 8 extra/special/per/atom 8", "")
    res = run_lammps(script, tmp_path)
    assert res.returncode != 0
    assert "extra/bond/per/atom" in (res.error_message() or ""), res.output[-1500:]


# ---------------------------------------------------------------------------
# output: dump grain/vtk and the renderer

def test_dump_grain_vtk_writes_the_split_grains_and_their_crack(tmp_path):
    import os
    import sys
    sys.path.insert(0, os.path.join(ldemtest.ROOT, "tools", "render"))
    import ldem_render
    (tmp_path / "lat.data").write_text(cube_lattice(4, 3, 3, a=A, axis=(0.6, 0.0, 0.8)))
    (tmp_path / "vtk").mkdir()
    script = lattice_split_script("on", 2).replace("run 2\n", """compute gs all grain-stress cleavage 1e3 1e3 0
dump v all grain/vtk 2 vtk/g_*.pvtu stress gs split split
run 2
""")
    res = run_lammps(script, tmp_path, nprocs=2)
    assert res.returncode == 0, res.output[-3000:]
    polys, owner, data, ncell = ldem_render.read_pvtu(str(tmp_path / "vtk" / "g_2.pvtu"))
    assert ncell == 37
    assert sorted(data["id"].astype(int)) == list(range(1, 38))
    # closed polyhedra of the grains' volumes (divergence theorem over the lab-frame faces)
    vol = np.zeros(ncell)
    for P, c in zip(polys, owner):
        for k in range(1, len(P) - 1):
            vol[c] += np.dot(P[0], np.cross(P[k], P[k + 1])) / 6.0
    assert abs(vol.sum() - 36 * A ** 3) < 1e-9 * 36 * A ** 3
    gen = dict(zip(data["id"].astype(int), data["generation"]))
    assert gen[18] == 1 and gen[37] == 1 and sum(gen.values()) == 2
    assert data["stress"].shape == (37, 6)
    # the cleavage facet of the split is the one crack; in tension it is mode 1
    cp, co, cd, nc = ldem_render.read_pvtu(str(tmp_path / "vtk" / "g_2_cracks.pvtu"))
    assert nc == 1 and sorted([int(cd["id1"][0]), int(cd["id2"][0])]) == [18, 37]
    mode = int(cd["mode"][0])
    assert mode in (1, 2)
    # before the split there is none
    assert ldem_render.read_pvtu(str(tmp_path / "vtk" / "g_0_cracks.pvtu"))[3] == 0
    out = tmp_path / "g.png"
    import subprocess
    proc = subprocess.run([sys.executable, os.path.join(ldemtest.ROOT, "tools", "render",
                           "ldem_render.py"), str(tmp_path / "vtk" / "g_2.pvtu"), "-o", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 10000
