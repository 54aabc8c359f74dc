"""Extreme transversely isotropic materials with fix fictitious-stress: E2/E1 = 10 and 30,
and nu12 at 0.98 of its positive-definite limit.  Each must be accurate in quasi-static
uniaxial tests across and along the isotropy plane, stay finite (never NaN) and bounded in
damped explicit dynamics at 0.9 of the estimated critical step, and the nearly singular
case must be warned about.  The undamped growth rate is printed (the averaged fictitious
force is not symmetric; see doc/fictitious_stress.md)."""
import re

import numpy as np
import pytest

import tilab
from ldemtest import READ_DATA, run_lammps, run_voronoi

LIMIT = lambda E1, E2, nu23: np.sqrt((1 - nu23) * E1 / (2 * E2))
MATERIALS = {
    "E2/E1=10": dict(E1=10e9, E2=100e9, G12=8e9, nu12=0.1, nu23=0.3),
    "E2/E1=30": dict(E1=5e9, E2=150e9, G12=5e9, nu12=0.05, nu23=0.3),
    "nu12=0.98 limit": dict(E1=54.4e9, E2=68.3e9, G12=17.1e9,
                            nu12=0.98 * LIMIT(54.4e9, 68.3e9, 0.3), nu23=0.3),
}


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    d = tmp_path_factory.mktemp("ext")
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 5, "--quiet",
                 "-o", "box.data"], d)
    return d, d / "box.data"


def dynamic_run(d, data, mat, E_R, damping, factor, steps=3000, force="average"):
    fs = (f"fix fs all fictitious-stress {mat['E1']} {mat['E2']} {mat['G12']} {mat['nu12']} "
          f"{mat['nu23']} axis 0 0 1 force {force}\n")
    damp = f"fix damp all damping/cundall {damping} {damping}\n" if damping else ""
    script = tilab.HEAD.format(cut=0.02) + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * {E_R}
{fs}compute dt all grain/timestep
fix 1 all nve/grain
{damp}velocity all create 7.5e18 5 loop geom
variable etot equal ke+ebond
thermo_style custom step ke ebond v_etot c_dt
thermo_modify format float %.10g
run 0 post no
variable dt equal {factor}*c_dt
timestep ${{dt}}
thermo 100
run {steps}
"""
    res = run_lammps(script, d, timeout=600, name="in.dyn")
    rows = []
    for line in res.stdout.split("\n"):
        w = line.split()
        if len(w) == 5 and w[0].isdigit():
            rows.append([float(v) for v in w])
    return res, np.array(rows)


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_extreme(box, name):
    d, data = box
    mat = MATERIALS[name]
    E_R = 0.5 * (mat["E1"] + mat["E2"])
    errs = []
    for beta, load_axis in ((0, (0, 0, 1)), (90, (1, 0, 0))):
        s, eps, _ = tilab.uniaxial(d, data, mat, load_axis, E_R, load=2, tag=f"x{beta}")
        Eth = 1 / tilab.compliance_lab(mat, load_axis)[2, 2]
        errs.append(s / eps[2, 2] / Eth - 1)
    print(f"{name}: apparent modulus error across {errs[0]:+.4f}, along {errs[1]:+.4f}")
    # 1000 grains: 0.3-0.6 % for E2/E1 = 10 and nu12 near the limit, 3.3 % across the
    # plane for E2/E1 = 30 (the soft direction carries the largest non-affine part)
    assert max(abs(e) for e in errs) < 0.05
    # damped explicit dynamics at 0.9 of the estimate: finite and decaying
    res, rows = dynamic_run(d, data, mat, E_R, 0.3, 0.9)
    assert res.returncode == 0, res.output[-2000:]
    assert np.all(np.isfinite(rows)) and rows[-1, 3] < rows[0, 3], rows[[0, -1]]
    # undamped at half the estimate: report the growth, require no NaN within 3000 steps
    res, rows = dynamic_run(d, data, mat, E_R, 0.0, 0.5)
    e = rows[:, 3]
    growth = (e[-1] / e[1]) ** (1 / (100 * (len(e) - 2))) - 1 if len(e) > 2 and e[1] > 0 else np.nan
    print(f"{name}: undamped energy ratio over 3000 steps {e[-1] / e[1]:.3g} "
          f"(growth {growth:.2e} per step)")
    assert "nan" not in res.output.lower()
    if name.startswith("nu12"):
        assert re.search(r"nu12 = \S+ is 0\.98\d of its positive-definite limit", res.output)
