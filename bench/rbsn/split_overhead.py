#!/usr/bin/python3
"""Cost of fix cleavage-split: the same grains and motion with breakable bonds and fix
fictitious-stress, (a) without the fix, (b) with it checking every 50 steps (the default)
and (c) every 10 steps, strengths never reached (no grain splits); and the cost of a
split event: (d) cleavage strengths so low that grains split at the first checks (check
every 50 steps, at most one generation).  Alternated and repeated (noisy machine); medians
of the loop time per step, and the fix's own account of the wall time it spent in checks
and in splits (its vector elements 9 and 10), which the noise of a shared machine does not
blur.  Not a test.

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
{{report}}
"""
cases = {"(a) no fix cleavage-split": "",
         "(b) fix, every 50, no split": "fix sp all cleavage-split 1e12 1e12 0 every 50",
         "(c) fix, every 10, no split": "fix sp all cleavage-split 1e12 1e12 0 every 10",
         "(d) fix, every 50, splitting": "fix sp all cleavage-split 1 1 0 every 50 generations 1"}

REPORT = 'print "SPLITTIME $(f_sp[9]:%.6f) $(f_sp[10]:%.6f) $(f_sp[1]+f_sp[2])"'
res = {k: [] for k in cases}
own = {k: [] for k in cases}
atoms = {}
for rep in range(args.repeat):
    for k, fix in cases.items():
        res[k].append(benchkit.timing(build, env, work,
                                      BASE.format(fix=fix, report=REPORT if fix else "")))
        text = open(f"{work}/screen.txt").read()
        atoms[k] = int(re.findall(r"^\s*\d+\s+(\d+)\s*$", text, re.M)[-1])
        m = re.search(r"^SPLITTIME (\S+) (\S+) (\S+)", text, re.M)
        if m:
            own[k].append(tuple(float(v) for v in m.groups()))
print(f"{args.grains} grains, {args.steps} steps, 1 rank; median of {args.repeat}\n")
print("| case | loop (ms/step) | vs (a) | grains at the end |")
print("|---|---|---|---|")
base = statistics.median(r[2] for r in res["(a) no fix cleavage-split"])
for k, v in res.items():
    loop = statistics.median(r[2] for r in v)
    print(f"| {k} | {1e3 * loop / args.steps:.2f} | {100 * (loop / base - 1):+.1f} % | {atoms[k]} |")
print("\nThe fix's own account (its vector elements 9 and 10):\n")
for k, v in own.items():
    if not v:
        continue
    tc, ts, ns = (statistics.median(r[i] for r in v) for i in range(3))
    loop = statistics.median(r[2] for r in res[k])
    every = 10 if "every 10" in k else 50
    nchecks = args.steps // every
    line = (f"* {k}: checks {tc:.3f} s = {100 * tc / loop:.2f} % of the loop, "
            f"{1e3 * tc / nchecks:.2f} ms per check")
    if ns > 0:
        line += f"; {ns:.0f} splits in {ts:.3f} s: {1e3 * ts / ns:.3f} ms per split"
    print(line)
