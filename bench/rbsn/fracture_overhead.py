#!/usr/bin/python3
"""Cost of the fracture code path of bond_style rbsn/aniso: the same grains and motion,
(a) unbreakable bonds, (b) breakable bonds whose strengths are never reached (the FRAC
loop: state test, spring state kept, criteria evaluated every step), (c) (b) with fix
fictitious-stress (rupture decided in the fix on the total force) against (d) the fix
with unbreakable bonds.  Alternated and repeated (noisy machine); medians of LAMMPS'
Bond and Modify times per step.  Not a test.

    bench/rbsn/fracture_overhead.py --build build [--grains 10000] [--steps 1000]
"""
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchkit  # noqa: E402

ap = benchkit.arguments()
args = ap.parse_args()
build = os.path.abspath(args.build)
env, work, L = benchkit.box(build, args.grains, "ldem_frbench_")
BASE = benchkit.head(L) + f"""bond_style rbsn/aniso
bond_coeff * 50e9 {{coeff}}
{{fix}}
fix 1 all nve/grain
velocity all create 1e16 1 loop geom
timestep 1e-7
thermo 100000
run {args.steps}
"""
STRONG = "sigma_t 1e12 c 1e12 phi 20 kc 1.5e9 phi_r 18"
FIX = "fix fs all fictitious-stress 30e9 70e9 20e9 0.2 0.3 axis 0 0 1"
cases = {"(a) unbreakable": ("", ""), "(b) breakable, none breaks": (STRONG, ""),
         "(d) unbreakable + fictitious": ("", FIX), "(c) breakable + fictitious": (STRONG, FIX)}


res = {k: [] for k in cases}
for rep in range(args.repeat):
    for k, (coeff, fix) in cases.items():
        res[k].append(benchkit.timing(build, env, work, BASE.format(coeff=coeff, fix=fix)))
print(f"{args.grains} grains, {args.steps} steps, 1 rank; median of {args.repeat}\n")
print("| case | Bond (ms/step) | Modify (ms/step) | loop (ms/step) |")
print("|---|---|---|---|")
loops = {}
for k, v in res.items():
    b, m, l = (1e3 * statistics.median(r[i] for r in v) / args.steps for i in range(3))
    loops[k] = l
    ref = {"(b) breakable, none breaks": "(a) unbreakable",
           "(c) breakable + fictitious": "(d) unbreakable + fictitious"}.get(k)
    extra = f" ({100 * (l / loops[ref] - 1):+.0f} %)" if ref in loops else ""
    print(f"| {k} | {b:.2f} | {m:.2f} | {l:.2f}{extra} |")
