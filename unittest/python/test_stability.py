"""A run whose time step is above the stable step stops with a message that names the time
step, instead of running on to absurd energies or dying with "Bond atoms missing"; a run
at a fraction of the estimate of compute grain/timestep is not stopped."""
import pytest

import ldemtest
from ldemtest import cube_lattice, run_lammps

A = 0.01


def script(factor, steps=3000):
    return ldemtest.LATTICE_HEAD + f"""{ldemtest.READ_DATA.format(file="lat.data")}
bond_style rbsn/aniso
bond_coeff * 68.3e9
fix fs all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3
variable vx atom 0.01*normal(0,1,4711)
variable vy atom 0.01*normal(0,1,4712)
variable vz atom 0.01*normal(0,1,4713)
velocity all set v_vx v_vy v_vz
fix 1 all nve/grain
compute dt all grain/timestep
thermo_style custom step ke c_dt
run 0 post no
timestep $({factor}*c_dt)
thermo 500
run {steps}
"""


@pytest.mark.parametrize("factor", [1.5, 3.0])
def test_an_unstable_time_step_is_an_error_naming_the_time_step(tmp_path, factor):
    (tmp_path / "lat.data").write_text(cube_lattice(4, 4, 4, a=A))
    res = run_lammps(script(factor, steps=20000), tmp_path, timeout=300)
    assert res.returncode != 0
    msg = res.error_message() or ""
    assert "the run is unstable" in msg and "time step" in msg, res.output[-2000:]


def test_a_stable_time_step_runs(tmp_path):
    (tmp_path / "lat.data").write_text(cube_lattice(4, 4, 4, a=A))
    res = run_lammps(script(0.5), tmp_path, timeout=300)
    assert res.returncode == 0, res.output[-2000:]
