#!/usr/bin/python3
"""Cost of fix fictitious-stress per step over plain rbsn/aniso: two runs on the same
grains, alternated and repeated (noisy machine): plain bonds, and bonds + fix
fictitious-stress.  Reports LAMMPS' Bond and Modify times per step.  A scene without the
fix runs no fictitious-stress code at all (the bond style has none).  Not a test.

    bench/rbsn/fictitious_overhead.py --build build [--grains 10000] [--steps 1000]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--build", default="build")
ap.add_argument("--grains", type=int, default=10000)
ap.add_argument("--steps", type=int, default=1000)
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--np", type=int, default=1)
args = ap.parse_args()
build = os.path.abspath(args.build)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           LD_LIBRARY_PATH=build)
work = tempfile.mkdtemp(prefix="ldem_fsbench_")
L = 0.05 * (args.grains / 1000) ** (1 / 3)
subprocess.run([f"{build}/ldem-voronoi", "--box", str(L), str(L), str(L), "--grains",
                str(args.grains), "--seed", "1", "--quiet", "-o", "g.data"], cwd=work, check=True,
               env=env)
BASE = f"""units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff {0.4 * L}
special_bonds lj 0 1 1 coul 0 1 1
read_data g.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
bond_style rbsn/aniso
bond_coeff * 50e9
{{fix}}
fix 1 all nve/grain
velocity all create 1e16 1 loop geom
timestep 1e-7
thermo 100000
run {args.steps}
"""
FIX = "fix fs {group} fictitious-stress 30e9 70e9 20e9 0.2 0.3 axis 0 0 1"
cases = {"rbsn/aniso only": "", "+ fictitious-stress": FIX.format(group="all")}


def timing(script):
    with open(f"{work}/in.b", "w") as f:
        f.write(script)
    cmd = [f"{build}/lmp", "-in", "in.b", "-log", "none", "-screen", "screen.txt"]
    if args.np > 1:
        cmd = ["mpirun", "-np", str(args.np), "--oversubscribe"] + cmd
    subprocess.run(cmd, cwd=work, check=True, env=env, capture_output=True)
    text = open(f"{work}/screen.txt").read()
    get = lambda name: float(re.search(rf"^{name}\s*\|\s*\S+\s*\|\s*(\S+)", text, re.M).group(1))
    loop = float(re.search(r"Loop time of (\S+)", text).group(1))
    return get("Bond"), get("Modify"), loop


res = {k: [] for k in cases}
for rep in range(args.repeat):
    for k, fix in cases.items():
        res[k].append(timing(BASE.format(fix=fix)))
print(f"{args.grains} grains, {args.steps} steps, {args.np} rank(s); median of {args.repeat}")
base = statistics.median(r[2] for r in res["rbsn/aniso only"])
for k, v in res.items():
    b, m, l = (statistics.median(r[i] for r in v) for i in range(3))
    print(f"  {k:34s} Bond {1e3 * b / args.steps:7.3f} ms/step  Modify {1e3 * m / args.steps:7.3f} "
          f"ms/step  loop {1e3 * l / args.steps:7.3f} ms/step  ({l / base:.2f}x)")
