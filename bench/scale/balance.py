#!/usr/bin/python3
"""Load balance on 2 ranks (bench/scale): where LAMMPS' default split of the box leaves the
ranks unequal work, and what `balance` and `fix balance` do about it.  Specimens:

* a cylinder of uniform grains (the UCS specimen's shape): the default split halves it;
* a box graded towards the centre of its top face (fine grains within R0 of the point,
  growing to RATIO times that size), as for a point load: most grains lie in the top half,
  which the default split gives to one rank.

Each case: Asan gneiss with fix fictitious-stress, undamped, small random velocities,
STEPS steps on 2 ranks, with (a) the default decomposition, (b) `balance 1.0 shift z 20
1.0` before the run (one cut moved along z until both ranks own the same number of grains),
(c) `balance 1.0 rcb` with `comm_style tiled`, (d) (b) plus `fix balance 100 1.05 shift z
20 1.0` during the run.  Reported: grains per rank (min/max), LAMMPS' Bond time min/max over
the ranks, the loop time per step.  Alternated and repeated (noisy machine), medians.
Not a test: it asserts nothing.

    bench/scale/balance.py --build build [--grains 20000] [--steps 300] [--repeat 3]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--build", default="build")
ap.add_argument("--grains", type=int, default=20000)
ap.add_argument("--steps", type=int, default=300)
ap.add_argument("--repeat", type=int, default=3)
args = ap.parse_args()
build = os.path.abspath(args.build)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           LD_LIBRARY_PATH=build)
work = tempfile.mkdtemp(prefix="ldem_balance_")

N = args.grains
D, H = 0.054 * (N / 1000) ** (1 / 3), 0.135 * (N / 1000) ** (1 / 3)
Lb = 0.1
SPECIMENS = {
    "cylinder, uniform": ["--cylinder", str(D), str(H), "--grains", str(N)],
    "box, graded to the top centre": ["--box", str(Lb), str(Lb), str(Lb), "--grains", str(N),
                                      "--grade", "0", "0", str(Lb / 2), "0.015", "3", "1.2"],
}
CASES = {
    "(a) default split": ("", ""),
    "(b) balance shift z": ("balance 1.0 shift z 20 1.0", ""),
    "(c) balance rcb": ("comm_style tiled\nbalance 1.0 rcb", ""),
    "(d) (b) + fix balance every 100": ("balance 1.0 shift z 20 1.0",
                                        "fix bal all balance 100 1.05 shift z 20 1.0"),
}


def script(cut, before, during):
    return f"""units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff {cut}
special_bonds lj 0 1 1 coul 0 1 1
read_data g.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
bond_style rbsn/aniso
bond_coeff * 68.3e9
{before}
fix ti all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3
fix 1 all nve/grain
{during}
velocity all create 1e16 1 loop geom
timestep 1e-7
thermo {args.steps}
run {args.steps}
"""


def run(cut, before, during):
    with open(f"{work}/in.b", "w") as f:
        f.write(script(cut, before, during))
    subprocess.run(["mpirun", "-np", "2", "--oversubscribe", f"{build}/lmp", "-in", "in.b",
                    "-log", "none", "-screen", "screen.txt"], cwd=work, check=True, env=env,
                   capture_output=True)
    text = open(f"{work}/screen.txt").read()
    row = lambda name: [float(v) for v in re.search(
        rf"^{name}\s*\|\s*(\S+)\s*\|\s*(\S+)\s*\|\s*(\S+)", text, re.M).groups()]
    loop = float(re.search(r"^Loop time of (\S+)", text, re.M).group(1))
    nl = re.search(r"^Nlocal:\s+(\S+) ave\s+(\S+) max\s+(\S+) min", text, re.M)
    return dict(loop=loop, bond=row("Bond"), comm=row("Comm"),
                nmax=float(nl.group(2)), nmin=float(nl.group(3)))


print(f"{N} grains, {args.steps} steps, 2 ranks; median of {args.repeat}\n")
print("| specimen | case | grains per rank (min / max) | Bond s (min / max) | Comm s (avg) "
      "| loop (ms/step) |")
print("|---|---|---|---|---|---|")
for sname, gen in SPECIMENS.items():
    subprocess.run([f"{build}/ldem-voronoi"] + gen + ["--seed", "1", "--quiet", "-o", "g.data"],
                   cwd=work, check=True, env=env)
    cut = 0.4 * (D if "cylinder" in sname else Lb)
    res = {k: [] for k in CASES}
    for rep in range(args.repeat):
        for k, (before, during) in CASES.items():
            res[k].append(run(cut, before, during))
    for k, v in res.items():
        med = lambda f: statistics.median(f(r) for r in v)
        print(f"| {sname} | {k} | {med(lambda r: r['nmin']):.0f} / {med(lambda r: r['nmax']):.0f} "
              f"| {med(lambda r: r['bond'][0]):.2f} / {med(lambda r: r['bond'][2]):.2f} "
              f"| {med(lambda r: r['comm'][1]):.2f} "
              f"| {1e3 * med(lambda r: r['loop']) / args.steps:.2f} |", flush=True)
