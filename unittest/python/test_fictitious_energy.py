"""fix fictitious-stress force symmetric: undamped explicit dynamics conserves
the total energy, kinetic + rotational + lattice (ebond) + fictitious (the fix's scalar),
because its forces are the exact gradient of its energy.  The averaged form, whose
stiffness is not symmetric, gains energy under the same measure.  Run by
bench/rbsn/energy_conservation.py for the tables of doc/fictitious_stress.md.
"""
import numpy as np
import pytest

import tilab
from ldemtest import READ_DATA, run_lammps, run_voronoi

HEAD = tilab.HEAD.format(cut=0.02)
# (constants, E_R): Asan gneiss with (E1+E2)/2; E2/E1 = 10 with E_R = 2 lambda_min(C)
MATERIALS = {
    "asan": (dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3), 61.35e9),
    "e2e1_10": (dict(E1=10e9, E2=100e9, G12=5e9, nu12=0.1, nu23=0.3), 19.58e9),
}


def energy_run(work, data, mat, E_R, form, steps, factor, nprocs=1, every=20, damp=0.0,
               extra=""):
    """Random velocities (about 0.05 m/s) and spins, no damping (or Cundall's local damping
    damp); returns the result and rows (step, kinetic + rotational, ebond, fictitious,
    total)."""
    m = mat
    script = HEAD + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * {E_R}
fix fs all fictitious-stress {m['E1']} {m['E2']} {m['G12']} {m['nu12']} {m['nu23']} axis 0 0 1 force {form} {extra}
compute dt all grain/timestep
compute pw all property/atom omegax omegay omegaz angmomx angmomy angmomz
variable erot atom 0.5*(c_pw[1]*c_pw[4]+c_pw[2]*c_pw[5]+c_pw[3]*c_pw[6])
compute er all reduce sum v_erot
compute ket all ke
variable kin equal c_ket+c_er
variable etot equal c_ket+c_er+ebond+f_fs
variable lx atom 1e-8*sin(12.9898*id+1)
variable ly atom 1e-8*sin(78.233*id+2)
variable lz atom 1e-8*sin(37.719*id+3)
velocity all create 2e16 4321 loop geom
set group all angmom v_lx v_ly v_lz
fix 1 all nve/grain
{f"fix damp all damping/cundall {damp} {damp}" if damp else ""}
thermo_style custom step v_kin ebond f_fs v_etot
thermo_modify format float %.15g norm no
run 0 post no
timestep $({factor}*c_dt)
thermo {every}
run {steps}
"""
    res = run_lammps(script, work, nprocs=nprocs, timeout=1800, name=f"in.energy_{form}")
    rows = []
    for line in res.stdout.split("\n"):
        w = line.split()
        if len(w) == 5 and w[0].isdigit():
            try:
                rows.append([float(v) for v in w])    # "nan" from a blown-up run stays
            except ValueError:
                pass    # not a thermo line
    return res, np.array(rows)


def drift(rows, steps):
    """Drift: change of the fitted linear trend of the total energy over the run, relative
    to its mean; fluctuation: its standard deviation (relative).  The first tenth of the
    run is left out: velocity Verlet's energy, measured at whole steps, settles within a
    few hundred steps from a start with all energy kinetic (an O((omega dt)^2) offset)."""
    keep = rows[:, 0] >= 0.1 * steps
    e = rows[keep, 4]
    slope = np.polyfit(rows[keep, 0], e, 1)[0]
    return abs(slope) * steps / e.mean(), np.std(e) / e.mean()


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    d = tmp_path_factory.mktemp("ebox")
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 5, "--quiet",
                 "-o", "box.data"], d)
    return d, d / "box.data"


@pytest.mark.parametrize("name", ["asan", "e2e1_10"])
def test_symmetric_conserves_energy(box, name):
    """1e4 undamped steps at half the estimated critical step: drift below 1e-4."""
    d, data = box
    mat, E_R = MATERIALS[name]
    res, rows = energy_run(d, data, mat, E_R, "symmetric", 10000, 0.5)
    assert res.returncode == 0, res.output[-2000:]
    assert np.all(np.isfinite(rows))
    dr, fl = drift(rows, 10000)
    print(f"{name}: drift {dr:.2e}, fluctuation {fl:.2e}")
    # both energies are really exchanged: the lattice and the fictitious part are loaded
    assert rows[-1, 2] > 0.2 * rows[-1, 4] and abs(rows[-1, 3]) > 1e-3 * rows[-1, 4]
    assert dr < 1e-4, dr
    assert fl < 2e-3, fl


def test_average_gains_energy(box):
    """The same measure detects the non-symmetric averaged form: Asan gneiss, 3000 steps."""
    d, data = box
    mat, E_R = MATERIALS["asan"]
    res, rows = energy_run(d, data, mat, E_R, "average", 3000, 0.5)
    assert res.returncode == 0, res.output[-2000:]
    dr, _ = drift(rows, 3000)
    print(f"average: drift {dr:.2e}, energy at the end / start {rows[-1, 4] / rows[0, 4]:.3g}")
    assert dr > 1e-2 and rows[-1, 4] > 1.2 * rows[0, 4]


def test_two_ranks(box):
    """2 ranks: the same energies as 1 rank (round-off of the summation order) and no drift."""
    d, data = box
    mat, E_R = MATERIALS["asan"]
    r1, rows1 = energy_run(d, data, mat, E_R, "symmetric", 2000, 0.5)
    r2, rows2 = energy_run(d, data, mat, E_R, "symmetric", 2000, 0.5, nprocs=2)
    assert r1.returncode == 0 and r2.returncode == 0, r2.output[-2000:]
    assert len(rows1) == len(rows2)
    # after 500 steps chaos has not yet amplified round-off beyond 1e-8
    k = int(np.searchsorted(rows1[:, 0], 500))
    assert np.allclose(rows2[:k + 1, 1:], rows1[:k + 1, 1:], rtol=1e-8, atol=1e-12 * rows1[0, 4])
    dr, _ = drift(rows2, 2000)
    assert dr < 1e-4, dr


def check_result(output):
    """(lowest / highest eigenvalue, critical step) from the stiffness check's log line."""
    import re
    m = re.search(r"lowest / highest (\S+)\); critical time step 2/omega_max = (\S+)", output)
    return (float(m.group(1)), float(m.group(2))) if m else None


def test_stiffness_check(box, tmp_path):
    """The stiffness check at setup (force symmetric): for E2/E1 = 10 (G12 = 5 GPa) the
    1000-grain box is stable up to E_R = 30 GPa and grows exponentially from 35 GPa
    (doc/fictitious_stress.md 7); the check finds the lowest eigenvalue of M^-1 K positive
    at 30 and negative at 35 GPa, where it stops the run, naming E_R and the constants.
    Its critical step 2/omega_max is above the estimate of compute grain/timestep, which
    is conservative."""
    d, data = box
    mat, _ = MATERIALS["e2e1_10"]
    res, rows = energy_run(tmp_path, data, mat, 30e9, "symmetric", 0, 0.5)
    assert res.returncode == 0, res.output[-1500:]
    ratio, dtc = check_result(res.output)
    print(f"E_R 30 GPa: lowest / highest {ratio:.3g}, critical step {dtc:.4g}")
    assert ratio > 0.0
    est = float(next(line.split()[1] for line in res.output.split("\n")
                     if line.startswith("timestep ") and "$" not in line)) / 0.5
    assert est < dtc < 3 * est
    res, _ = energy_run(tmp_path, data, mat, 35e9, "symmetric", 0, 0.5)
    assert res.returncode != 0
    msg = res.error_message() or ""
    assert "is indefinite" in msg and "E_R = 3.5e+10 with E1 1e+10 E2 1e+11 G12 5e+09" in msg, msg
    ratio, _ = check_result(res.output)
    print(f"E_R 35 GPa: lowest / highest {ratio:.3g}")
    assert ratio < -1e-3
    # check warn: the same verdict, and the run goes on; check no: no check
    res, _ = energy_run(tmp_path, data, mat, 35e9, "symmetric", 0, 0.5, extra="check warn")
    assert res.returncode == 0 and "is indefinite" in res.output
    res, _ = energy_run(tmp_path, data, mat, 35e9, "symmetric", 0, 0.5, extra="check no")
    assert res.returncode == 0 and check_result(res.output) is None


def test_stiffness_check_two_ranks(box, tmp_path):
    """The Lanczos start vector depends on the grain IDs only: 2 ranks give the same
    extreme eigenvalues (round-off of the force sums apart)."""
    d, data = box
    mat, _ = MATERIALS["e2e1_10"]
    r1, _ = energy_run(tmp_path, data, mat, 40e9, "symmetric", 0, 0.5, extra="check warn")
    r2, _ = energy_run(tmp_path, data, mat, 40e9, "symmetric", 0, 0.5, nprocs=2,
                       extra="check warn")
    a, b = check_result(r1.output), check_result(r2.output)
    assert a[0] < 0 and b[0] == pytest.approx(a[0], rel=1e-3) and b[1] == pytest.approx(a[1], rel=1e-6)


def test_indefinite_stiffness_warning(box, tmp_path):
    """E_R above twice the smallest eigenvalue of C: a warning that names the constants."""
    d, data = box
    mat, _ = MATERIALS["e2e1_10"]
    res, _ = energy_run(tmp_path, data, mat, 55e9, "symmetric", 0, 0.5, extra="check warn")
    assert "is more than twice the smallest eigenvalue" in res.output
    assert "E1 1e+10 E2 1e+11 G12 5e+09" in res.output, res.output[-1500:]


def test_slivers_keep_a_large_E_R_stable(box, tmp_path):
    """The indefinite modes of a large E_R are the slivers': without the lattice's energy
    there a surface grain's slivers carry only C - E_R I.  E2/E1 = 10 at E_R = 55 GPa (5.6
    lambda_min): without slivers the check finds the stiffness indefinite (lowest / highest
    -0.023 here) and the run grows; with slivers yes it finds no negative eigenvalue
    (measured 2026-12-21: 1.7e-4) and 4000 undamped steps keep the energy (drift 3.4e-5;
    the stability study of doc/fictitious_stress.md 7: all 20 cases stable with slivers, up
    to 30 lambda_min)."""
    d, data = box
    mat, _ = MATERIALS["e2e1_10"]
    res, _ = energy_run(tmp_path, data, mat, 55e9, "symmetric", 0, 0.5, extra="check warn")
    without, _ = check_result(res.output)
    res, rows = energy_run(tmp_path, data, mat, 55e9, "symmetric", 4000, 0.5,
                           extra="slivers yes")
    assert res.returncode == 0, res.output[-2000:]
    ratio, _ = check_result(res.output)
    dr, fl = drift(rows, 4000)
    print(f"E_R 55 GPa: lowest / highest {without:.3g} without slivers, {ratio:.3g} with; "
          f"drift {dr:.2e}, fluctuation {fl:.2e}")
    assert without < -1e-3 and ratio > 0
    assert np.all(np.isfinite(rows)) and dr < 1e-4


def rupture_run(work, data, nprocs=1, extra=""):
    """Asan gneiss at E_R = 34 GPa (below the smallest eigenvalue 34.2 GPa of C), bonds of
    tensile strength 1 MPa, frictionless contacts: random velocities break about 15 bonds in
    the first 1000 undamped steps; then no bond can break (strengths 1e20) for 2000 more.
    Rows: step, tension ruptures, ebond, fictitious, total, fictitious energy released,
    grain re-solves, spring energy released (compute rbsn/fracture)."""
    m = MATERIALS["asan"][0]
    script = HEAD + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * 34e9 sigma_t 1e6 c 1e9 phi 30 kc 1e8 phi_r 0
fix fs all fictitious-stress {m['E1']} {m['E2']} {m['G12']} {m['nu12']} {m['nu23']} axis 0 0 1 force symmetric {extra}
compute dt all grain/timestep
compute fr all rbsn/fracture
compute pw all property/atom omegax omegay omegaz angmomx angmomy angmomz
variable erot atom 0.5*(c_pw[1]*c_pw[4]+c_pw[2]*c_pw[5]+c_pw[3]*c_pw[6])
compute er all reduce sum v_erot
compute ket all ke
variable etot equal c_ket+c_er+ebond+f_fs
velocity all create 2e16 4321 loop geom
fix 1 all nve/grain
thermo_style custom step c_fr[1] ebond f_fs v_etot f_fs[5] f_fs[6] c_fr[5]
thermo_modify format float %.15g norm no
run 0 post no
timestep $(0.5*c_dt)
thermo 20
run 1000
bond_coeff * 34e9 sigma_t 1e20 c 1e20 phi 30 kc 1e8 phi_r 0
run 2000
"""
    res = run_lammps(script, work, nprocs=nprocs, timeout=900, name="in.ruptures")
    rows = []
    for line in res.stdout.split("\n"):
        w = line.split()
        if len(w) == 8 and w[0].isdigit():
            try:
                rows.append([float(v) for v in w])
            except ValueError:
                pass    # not a thermo line
    return res, np.array(rows)


def trend(steps, e):
    """Change of the fitted linear trend of e over the rows, relative to its mean."""
    slope = np.polyfit(steps, e, 1)[0]
    return abs(slope) * (steps[-1] - steps[0]) / e.mean()


def rupture_balance(rows):
    """Ruptures, re-solves and the energy balance of a rupture_run: prints them and returns
    (ruptures, re-solves, trend of the total, trend of total + released energy)."""
    broken, resolved = rows[-1, 1], rows[-1, 6]
    print(f"ruptures {broken:g}, grain re-solves {resolved:g}, released: springs "
          f"{rows[-1, 7]:.3g} J, fictitious {rows[-1, 5]:.3g} J")
    keep = rows[:, 0] >= 100    # Verlet's offset from the all-kinetic start has settled
    st, etot = rows[keep, 0], rows[keep, 4]
    bal = etot + rows[keep, 5] + rows[keep, 7]
    dt_tot, dt_bal = trend(st, etot), trend(st, bal)
    print(f"trend: total {dt_tot:.2e}, total + released {dt_bal:.2e} "
          f"(fluctuation {np.std(bal) / bal.mean():.2e})")
    return broken, resolved, dt_tot, dt_bal


def test_symmetric_after_ruptures(box, tmp_path):
    """Ruptures re-solve the weights of the cracked grains and their neighbours (broken
    facets as surface faces).  The energy balance closes across ruptures: kinetic +
    lattice + fictitious + the energy the ruptures released (springs: compute
    rbsn/fracture[5]; fictitious: the re-solves' change of the energy function, f_fs[5])
    has no trend over the 3000 undamped steps (1e-4, as without cracks), while the total
    without the released energy falls by more than 3e-3; between ruptures the forces are
    the exact gradient.  2 ranks: the same ruptures, re-solves and energies (1e-8: chaos
    amplifies the summation order's round-off over 3000 steps; measured 2026-12-22 up to
    2.1e-9, the released fictitious energy, a difference of two energies, the largest)."""
    d, data = box
    r1, rows1 = rupture_run(tmp_path, data)
    assert r1.returncode == 0, r1.output[-2000:]
    broken, resolved, dt_tot, dt_bal = rupture_balance(rows1)
    assert broken >= 5 and resolved >= 5 * broken
    assert dt_tot > 3e-3
    assert dt_bal < 1e-4, dt_bal
    after = rows1[rows1[:, 0] >= 1100]
    assert np.all(after[:, 1] == broken) and trend(after[:, 0], after[:, 4]) < 1e-4
    r2, rows2 = rupture_run(tmp_path, data, nprocs=2)
    assert r2.returncode == 0, r2.output[-2000:]
    assert rows2.shape == rows1.shape and np.all(rows2[:, 1] == rows1[:, 1])
    assert np.all(rows2[:, 6] == rows1[:, 6])
    assert np.allclose(rows2[:, 2:], rows1[:, 2:], rtol=1e-8, atol=1e-12 * rows1[0, 4])


@pytest.mark.parametrize("extra", ["", "slivers yes"])
def test_symmetric_fused_and_own_passes_agree(box, tmp_path, extra):
    """With one fix the bond style makes the symmetric form's first pass and, after the
    fix's per-grain step, the springs with the fix's forces in one pass over the bonds
    (BondRBSNAniso::tally_sym, springs_and_symmetric); with a second fix (here on an empty
    group) the fix makes its first pass and its forces in loops of its own, from its own
    lab-frame nuclei (symmetric_pass1, apply_symmetric), and the bond loop the springs.
    Both give the same ruptures, re-solves and energies through the run of
    test_symmetric_after_ruptures (1e-8; measured 2026-12-22: 5.6e-9 at most, 3.5e-10 over
    the first 300 steps, the rest chaos)."""
    d, data = box
    m = MATERIALS["asan"][0]
    two = (f"{extra}\ngroup nobody empty\nfix fs2 nobody fictitious-stress {m['E1']} "
           f"{m['E2']} {m['G12']} {m['nu12']} {m['nu23']} axis 0 0 1 force symmetric {extra}")
    r1, rows1 = rupture_run(tmp_path, data, extra=extra)
    assert r1.returncode == 0, r1.output[-2000:]
    r2, rows2 = rupture_run(tmp_path, data, extra=two)
    assert r2.returncode == 0, r2.output[-2000:]
    assert rows2.shape == rows1.shape and rows1[-1, 1] >= 5
    assert np.all(rows2[:, 1] == rows1[:, 1]) and np.all(rows2[:, 6] == rows1[:, 6])
    early = rows1[:, 0] <= 300
    assert np.allclose(rows2[early, 2:], rows1[early, 2:], rtol=1e-9, atol=1e-12 * rows1[0, 4])
    assert np.allclose(rows2[:, 2:], rows1[:, 2:], rtol=1e-8, atol=1e-12 * rows1[0, 4])


def test_symmetric_after_ruptures_with_slivers(box, tmp_path):
    """The same with 'slivers yes': the lattice's energy of the slivers, which ruptures add
    to (a cut facet is a face of both grains), is part of the energy function, and a
    re-solve's change of it is part of the released fictitious energy (the old sliver
    energy from the old bonds' least-squares sums).  Measured 2026-12-21: 11 ruptures, 118
    re-solves, trend of total + released 8.5e-5 (fluctuation 1.7e-4 over this window;
    3e-5 over 6000 steps after the ruptures), the total alone falls by 6e-3; 2 ranks the
    same ruptures and re-solves, energies to 3e-9 (chaos amplifies the summation order's
    round-off over 3000 steps)."""
    d, data = box
    r1, rows1 = rupture_run(tmp_path, data, extra="slivers yes")
    assert r1.returncode == 0, r1.output[-2000:]
    broken, resolved, dt_tot, dt_bal = rupture_balance(rows1)
    assert broken >= 5 and resolved >= 5 * broken and rows1[-1, 5] > 0
    assert dt_tot > 3e-3
    assert dt_bal < 1.5e-4, dt_bal
    r2, rows2 = rupture_run(tmp_path, data, nprocs=2, extra="slivers yes")
    assert r2.returncode == 0, r2.output[-2000:]
    assert rows2.shape == rows1.shape and np.all(rows2[:, 1] == rows1[:, 1])
    assert np.all(rows2[:, 6] == rows1[:, 6])
    assert np.allclose(rows2[:, 2:], rows1[:, 2:], rtol=1e-8, atol=1e-12 * rows1[0, 4])
