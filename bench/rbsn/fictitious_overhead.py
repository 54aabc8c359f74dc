#!/usr/bin/python3
"""Cost of fix fictitious-stress per step over plain rbsn/aniso: two runs on the same
grains, alternated and repeated (noisy machine): plain bonds, bonds + fix
fictitious-stress in the symmetric form (with and without the sliver term of the surface
grains, `slivers yes`), with the averaged facet force (the default), and with the compact
facet force.  Reports LAMMPS' Bond and Modify times per step.  A scene without the
fix runs no fictitious-stress code at all (the bond style has none).  Not a test.

    bench/rbsn/fictitious_overhead.py --build build [--grains 10000] [--steps 1000]
"""
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchkit  # noqa: E402

ap = benchkit.arguments()
ap.add_argument("--np", type=int, default=1)
ap.add_argument("--cases", default="", help="only the cases whose name contains one of these "
                "comma-separated words (the plain lattice always runs), e.g. 'symmetric'")
args = ap.parse_args()
build = os.path.abspath(args.build)
env, work, L = benchkit.box(build, args.grains, "ldem_fsbench_")
BASE = benchkit.head(L) + f"""bond_style rbsn/aniso
bond_coeff * 50e9
{{fix}}
fix 1 all nve/grain
velocity all create 1e16 1 loop geom
timestep 1e-7
thermo 100000
run {args.steps}
"""
FIX = "fix fs {group} fictitious-stress 30e9 70e9 20e9 0.2 0.3 axis 0 0 1"
cases = {"rbsn/aniso only": "", "+ fictitious-stress force symmetric": FIX.format(group="all") + " force symmetric",
         "+ fictitious-stress force symmetric slivers yes": FIX.format(group="all") + " force symmetric slivers yes",
         "+ fictitious-stress (average)": FIX.format(group="all"),
         "+ fictitious-stress force compact": FIX.format(group="all") + " force compact"}
if args.cases:
    words = args.cases.split(",")
    cases = {k: v for k, v in cases.items() if not v or any(w in k for w in words)}

res = {k: [] for k in cases}
for rep in range(args.repeat):
    for k, fix in cases.items():
        res[k].append(benchkit.timing(build, env, work, BASE.format(fix=fix), args.np))
print(f"{args.grains} grains, {args.steps} steps, {args.np} rank(s); median of {args.repeat}\n")
print("| case | Bond (ms/step) | Modify (ms/step) | loop (ms/step) |")
print("|---|---|---|---|")
base = statistics.median(r[2] for r in res["rbsn/aniso only"])
for k, v in res.items():
    b, m, l = (1e3 * statistics.median(r[i] for r in v) / args.steps for i in range(3))
    print(f"| {k} | {b:.2f} | {m:.2f} | {l:.2f} ({l / (1e3 * base / args.steps):.2f}x) |")
