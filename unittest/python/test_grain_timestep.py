"""fix grain/timestep: the time step follows the present stiffness of the lattice.

Two cube grains with a breakable bond, pulled apart by a suddenly applied force: the
step starts at factor x the estimate of compute grain/timestep, falls at the step after
the rupture to factor x the estimate with the broken facet as a contact (kc = 4 x the
bond's normal stiffness here; with `broken F2`, F2 x), and the elapsed time adds each
step's own step.  Bad input.
"""
import pytest

import ldemtest
from ldemtest import cube_lattice, run_lammps

HEAD = ldemtest.LATTICE_HEAD
A = 0.01                     # cube edge (m): facet area 1e-4 m2, h = 0.01 m
E_R = 50e9
KN = E_R * A                 # E A / h = 5e8 N/m
KC = 4 * KN
BREAK = f"sigma_t 10e6 c 30e6 phi 30 kc {KC} phi_r 20"
FACTOR = 0.5


def two_cubes(tmp_path, setup):
    data = tmp_path / "two.data"
    data.write_text(cube_lattice(2, 1, 1, a=A))
    return ldemtest.open_lammps(tmp_path, HEAD, data, setup)


def read_columns(path):
    rows = []
    for line in open(path):
        if line.startswith("#"):
            continue
        rows.append([float(v) for v in line.split()])
    return rows


@pytest.mark.parametrize("broken", [None, 0.25])
def test_step_follows_the_rupture_and_time_adds_up(tmp_path, broken):
    after = FACTOR if broken is None else broken
    lmp = two_cubes(tmp_path, f"""bond_style rbsn/aniso
bond_coeff * {E_R} {BREAK}
compute est all grain/timestep
compute frac all rbsn/fracture
fix nve all nve/grain
fix dt all grain/timestep 1 {FACTOR}{'' if broken is None else f' broken {broken}'}
thermo_style custom step time dt c_est f_dt
run 0 post no
""")
    dt0 = lmp.extract_global("dt")
    est0 = lmp.extract_compute("est", 0, 0)
    assert dt0 == pytest.approx(FACTOR * est0, rel=1e-14)
    # pulled apart from rest by 600 N each: the bond (strength sigma_t A = 1 kN) overshoots
    # to about twice the pull and breaks a few steps in
    lmp.commands_string(f"""group g2 id 2
group g1 id 1
fix pull2 g2 addforce 600 0 0
fix pull1 g1 addforce -600 0 0
fix p all print 1 "$(step) $(time:%.17g) $(dt:%.17g) $(c_frac[1]) $(f_dt[1]) $(f_dt[2])" file {tmp_path / 'dt.txt'} screen no
run 20 post no
""")
    rows = read_columns(tmp_path / "dt.txt")
    # fix print writes at the setup (step 0) too
    assert rows[0][0] == 0 and rows[0][1] == 0.0
    rows = rows[1:]
    assert [r[0] for r in rows] == list(range(1, 21))
    broken = [r[3] for r in rows]
    assert broken[-1] == 1, "the bond did not break: the test does not test the fix"
    k = broken.index(1)
    assert k > 0, "the bond broke in the first step: choose a slower pull"
    est1 = lmp.extract_compute("est", 0, 0)
    dt1 = lmp.extract_global("dt")
    # a broken facet counts kc = 4 k_n: the step falls (and with broken F2 the factor is F2)
    assert est1 < 0.8 * est0
    assert dt1 == pytest.approx(after * est1, rel=1e-14)
    # the step of row k (the rupture step) still ran with dt0; the fix set dt1 at its end
    assert all(r[2] == pytest.approx(dt0, rel=1e-14) for r in rows[:k])
    assert all(r[2] == pytest.approx(dt1, rel=1e-14) for r in rows[k:])
    # the elapsed time: every step advanced by the step it ran with
    t = 0.0
    for j, r in enumerate(rows):
        t += dt0 if j <= k else dt1
        assert r[1] == pytest.approx(t, rel=1e-12)
    # estimates: the setup of each run and the rupture; changes: dt0 once, dt1 once
    assert rows[-1][4] == 3
    assert rows[-1][5] == 2
    lmp.close()


def test_contacts_all_gives_the_bound_from_the_start(tmp_path):
    lmp = two_cubes(tmp_path, f"""bond_style rbsn/aniso
bond_coeff * {E_R} {BREAK}
compute bound all grain/timestep contacts all
compute est all grain/timestep
fix dt all grain/timestep 1 {FACTOR} contacts all
thermo_style custom step c_bound c_est
run 0 post no
""")
    dt = lmp.extract_global("dt")
    assert dt == pytest.approx(FACTOR * lmp.extract_compute("bound", 0, 0), rel=1e-14)
    assert dt < 0.8 * FACTOR * lmp.extract_compute("est", 0, 0)
    lmp.close()


def error_of(tmp_path, commands):
    (tmp_path / "two.data").write_text(cube_lattice(2, 1, 1, a=A))
    res = run_lammps(HEAD + ldemtest.READ_DATA.format(file="two.data") + "\n" + commands,
                     tmp_path)
    assert res.returncode != 0
    return res.error_message() or res.output[-1500:]


BAD = [
    ("fix d all grain/timestep 1", "fix grain/timestep (N factor)"),
    ("fix d all grain/timestep 0 0.5", "N = 0 must be a positive number of steps"),
    ("fix d all grain/timestep 1 0", "factor = 0 must be in (0, 1]"),
    ("fix d all grain/timestep 1 1.5", "factor = 1.5 must be in (0, 1]"),
    ("fix d all grain/timestep 1 0.5 contacts some", "must be 'broken' or 'all', not some"),
    ("fix d all grain/timestep 1 0.5 min -1", "min = -1 must be >= 0"),
    ("fix d all grain/timestep 1 0.5 broken 0", "broken factor = 0 must be in (0, 1]"),
    ("fix d all grain/timestep 1 0.5 broken", "fix grain/timestep broken"),
    ("fix d all grain/timestep 1 0.5 wobble 1", "Unknown fix grain/timestep keyword wobble"),
    # the estimate is about 2e-6 s here: a floor above it stops the run
    ("fix d all grain/timestep 1 0.5 min 1\nrun 0", "below min = 1"),
]


@pytest.mark.parametrize("line,message", BAD)
def test_bad_input(tmp_path, line, message):
    msg = error_of(tmp_path, f"bond_style rbsn/aniso\nbond_coeff * {E_R} {BREAK}\n{line}\n")
    assert message in msg, msg


def test_needs_its_bond_style(tmp_path):
    msg = error_of(tmp_path, "bond_style zero\nbond_coeff *\nfix d all grain/timestep 1 0.5\nrun 0\n")
    assert "requires bond_style rbsn/aniso" in msg, msg
