"""The soak run (tools/ldem test --full): 1e6 steps of a small damped specimen.

120 Voronoi grains with breakable bonds (strong enough not to break), fix
fictitious-stress, pair granular contacts and local damping, held at the bottom and
pressed at the top by a constant force: the specimen settles and must then stay where it
is.  Over the 1e6 steps: no nan in any output; after settling, the grain positions and the
fictitious energy do not drift (1e-9 of the displacement and of the energy); the resident
memory of lmp, sampled every second, does not grow once the run is under way (less than
1 MB between 20 % and 100 % of the run: LDEM allocates only at setup and when a bond
breaks or a grain splits, and here nothing breaks)."""
import os
import subprocess
import time

import numpy as np

import ldemtest
from ldemtest import READ_DATA, run_voronoi, thermo_rows

STEPS = int(os.environ.get("LDEM_SOAK_STEPS", 1_000_000))
SCRIPT = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify vel yes cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
""" + READ_DATA.format(file="soak.data") + f"""
bond_style rbsn/aniso
bond_coeff * 68.3e9 sigma_t 1e9 c 1e9 phi 30 kc 1.5e9 phi_r 18
fix tiso all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3
pair_style granular
pair_coeff * * hooke 1.5e9 0.0 tangential linear_history 1.5e9 0.0 0.32 damping viscoelastic
variable zlo equal bound(all,zmin)
variable zhi equal bound(all,zmax)
region rbot block INF INF INF INF INF $(v_zlo+0.003) units box
region rtop block INF INF INF INF $(v_zhi-0.003) INF units box
group bot region rbot
group top region rtop
group free subtract all bot
fix nve free nve/grain
fix hold bot setforce 0 0 0
variable fz equal -2e4/count(top)
fix press top addforce 0 0 v_fz
fix damp free damping/cundall 0.3 0.3
compute dt all grain/timestep
compute ke all ke
variable zc equal xcm(all,z)
thermo_style custom step c_dt c_ke f_tiso v_zc
thermo_modify format float %.15e
run 0 post no
timestep $(0.5*c_dt)
thermo {STEPS // 100}
run {STEPS}
write_dump all custom final.dump id x y z modify sort id format float %.17g
"""


def test_soak(tmp_path):
    run_voronoi(["--box", 0.02, 0.02, 0.03, "--grains", 120, "--seed", 4, "-o", "soak.data"],
                tmp_path)
    (tmp_path / "in.soak").write_text(SCRIPT)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.time()
    proc = subprocess.Popen([ldemtest.LMP, "-in", "in.soak", "-log", "log.lammps"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    rss = []
    while proc.poll() is None:
        try:
            with open(f"/proc/{proc.pid}/status") as f:
                kb = [int(l.split()[1]) for l in f if l.startswith("VmRSS:")]
            if kb:
                rss.append((time.time() - t0, kb[0]))
        except (FileNotFoundError, ProcessLookupError):
            break
        time.sleep(1.0)
    out = proc.stdout.read()
    assert proc.returncode == 0, out[-3000:]
    wall = time.time() - t0
    log = (tmp_path / "log.lammps").read_text()
    rows = np.array([[step] + v for step, v in sorted(thermo_rows(log).items())
                     if len(v) == 4 and step > 0])
    assert len(rows) >= 100, log[-2000:]
    assert np.isfinite(rows).all()
    ke, W, zc = rows[:, 2], rows[:, 3], rows[:, 4]
    # settled in the first half; the second half does not move
    half = rows[:, 0] >= STEPS / 2
    z0 = zc[0]
    settle = abs(zc[-1] - z0) + 1e-30
    assert abs(W[-1]) > 0     # the specimen is loaded (W: the fictitious part, any sign)
    assert np.ptp(zc[half]) <= 1e-9 * max(settle, 1e-6), (np.ptp(zc[half]), settle)
    assert np.ptp(W[half]) <= 1e-9 * abs(W[-1]), (np.ptp(W[half]), W[-1])
    assert ke[-1] <= 1e-12 * abs(W[-1]) + 1e-30
    t = np.array([r[0] for r in rss])
    m = np.array([r[1] for r in rss], float)
    late = m[t >= 0.2 * wall]
    growth = late.max() - late[0]       # increase since 20 % (freeing at the end is no growth)
    print(f"soak: {STEPS} steps in {wall:.1f} s; RSS {m.min() / 1024:.1f} .. {m.max() / 1024:.1f} MB, "
          f"growth after 20 %: {growth / 1024:.3f} MB; zc drift in the second "
          f"half {np.ptp(zc[half]):.3e} m (settling {settle:.3e} m); energy {W[-1]:.6e} J, "
          f"its drift {np.ptp(W[half]):.3e} J; final ke {ke[-1]:.3e} J")
    assert len(late) >= 5
    assert growth < 1024, (late[0], late.max())
