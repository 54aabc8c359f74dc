#!/usr/bin/python3
"""Cost of fix cleavage-split: the same grains and motion with breakable bonds and fix
fictitious-stress, (a) without the fix, (b) with it checking every 50 steps (the default)
and (c) every 10 steps, strengths never reached (no grain splits); and the cost of a
split event: (d) cleavage strengths so low that grains split at the first checks (check
every 50 steps, at most one generation).  Alternated and repeated (noisy machine); medians
of the loop time per step.  Not a test.

    bench/rbsn/split_overhead.py --build build [--grains 10000] [--steps 1000]
"""
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchkit  # noqa: E402

ap = benchkit.arguments()
args = ap.parse_args()
build = os.path.abspath(args.build)
env, work, L = benchkit.box(build, args.grains, "ldem_splitbench_")
head = benchkit.head(L).replace("faces Faces\n", "faces Faces extra/bond/per/atom 12 "
                                "extra/special/per/atom 12\n")
BASE = head + f"""bond_style rbsn/aniso
bond_coeff * 60e9 sigma_t 1e12 c 1e12 phi 20 kc 1.5e9 phi_r 18
fix fs all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3 axis 0 0 1
{{fix}}
fix 1 all nve/grain
velocity all create 1e16 1 loop geom
timestep 1e-7
thermo_style custom step atoms
thermo 100000
run {args.steps}
"""
cases = {"(a) no fix cleavage-split": "",
         "(b) fix, every 50, no split": "fix sp all cleavage-split 1e12 1e12 0 every 50",
         "(c) fix, every 10, no split": "fix sp all cleavage-split 1e12 1e12 0 every 10",
         "(d) fix, every 50, splitting": "fix sp all cleavage-split 1 1 0 every 50 generations 1"}

res = {k: [] for k in cases}
atoms = {}
for rep in range(args.repeat):
    for k, fix in cases.items():
        res[k].append(benchkit.timing(build, env, work, BASE.format(fix=fix)))
        text = open(f"{work}/screen.txt").read()
        atoms[k] = int(re.findall(r"^\s*\d+\s+(\d+)\s*$", text, re.M)[-1])
print(f"{args.grains} grains, {args.steps} steps, 1 rank; median of {args.repeat}")
base = statistics.median(r[2] for r in res["(a) no fix cleavage-split"])
for k, v in res.items():
    loop = statistics.median(r[2] for r in v)
    print(f"  {k:32s} loop {1e3 * loop / args.steps:8.3f} ms/step  ({100 * (loop / base - 1):+5.1f} %)"
          f"  grains at the end {atoms[k]}")
nsplit = atoms["(d) fix, every 50, splitting"] - args.grains
if nsplit > 0:
    extra = statistics.median(r[2] for r in res["(d) fix, every 50, splitting"]) - \
        statistics.median(r[2] for r in res["(b) fix, every 50, no split"])
    print(f"  split events: {nsplit} splits cost {extra:.3f} s more than (b): "
          f"{1e3 * extra / nsplit:.3f} ms per split")
