#!/usr/bin/python3
"""Benchmark: bond_style rbsn/aniso against LAMMPS' bpm/rotational on the same grains and
the same bond graph, alternating runs in one invocation (the machine is noisy), on 1 and
2 MPI ranks.  Prints bond-steps per second from LAMMPS' own "Bond" timing line, and the
whole step (LAMMPS' loop time: bonds, integration, communication) of rbsn/aniso alone, of
rbsn/aniso with fix fictitious-stress (the TI elasticity, force average) and of
bpm/rotational.

    bench/rbsn/rbsn_vs_bpm.py --build build [--grains 10000] [--steps 1000] [--repeat 3]
                              [--ranks 1,2,2b]

Rank counts: N, the default decomposition (LAMMPS halves the box); Nb, the same after a
warm-up run of 100 steps and `balance ... weight time` (each rank's share from its
measured Pair + Bond + Neigh time: what a user does where the cores are not equally fast,
as on this VM), the same for all three styles; the timed run follows.  Single-rank runs
are pinned to one core (benchkit.pinned).

Not a test: it asserts nothing.  `tools/ldem bench rbsn` writes its table into doc/performance.md.
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import benchkit  # noqa: E402

ap = benchkit.arguments()
ap.add_argument("--ranks", default="1,2,2b")
args = ap.parse_args()
build = os.path.abspath(args.build)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           LD_LIBRARY_PATH=build)
work = tempfile.mkdtemp(prefix="ldem_bench_")
L = benchkit.edge(args.grains)
subprocess.run([f"{build}/ldem-voronoi", "--box", str(L), str(L), str(L), "--grains",
                str(args.grains), "--seed", "1", "--quiet", "-o", "grains.data"], cwd=work,
               check=True, env=env)

# the same grains as bpm/sphere particles: diameter = 2 x contact radius, same mass
atoms, bonds, box, centre = [], [], [], {}
with open(f"{work}/grains.data") as f:
    sec = None
    for line in f:
        s = line.split("#")[0].strip()
        if not s:
            continue
        if s in ("Atoms", "Bonds", "Grains", "Vertices", "Faces"):
            sec = s
            continue
        w = s.split()
        if sec is None and len(w) == 4 and w[2].endswith("lo"):
            box.append(s)
        elif sec == "Atoms":
            vol, m, r = float(w[2]), float(w[3]), float(w[4])
            rho = m / (4 / 3 * np.pi * r ** 3)
            atoms.append(f"{w[0]} 1 {w[1]} {2 * r:.17g} {rho:.17g} {w[5]} {w[6]} {w[7]}")
            centre[w[0]] = np.array([float(w[5]), float(w[6]), float(w[7])])
        elif sec == "Bonds":
            bonds.append(s)
with open(f"{work}/bpm.data", "w") as f:
    f.write(f"bpm/sphere copy of grains.data\n\n{len(atoms)} atoms\n1 atom types\n"
            f"{len(bonds)} bonds\n1 bond types\n\n" + "\n".join(box) + "\n\nAtoms # bpm/sphere\n\n"
            + "\n".join(atoms) + "\n\nBonds\n\n" + "\n".join(bonds) + "\n")

COMMON = """units si
boundary s s s
comm_modify cutoff {cut} vel yes
special_bonds lj 0 1 1 coul 0 1 1
newton on on
"""
RBSN = COMMON + """atom_style grain
atom_modify map array
read_data grains.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
bond_style rbsn/aniso
bond_coeff * 60e9
fix 1 all nve/grain
velocity all create 1e16 1 loop geom
timestep 2e-8
thermo 100000
run {steps}
"""
RBSN_TI = RBSN.replace("fix 1 all nve/grain", "fix ti all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3\n"
                                               "fix 1 all nve/grain")
BPM = COMMON + """atom_style bpm/sphere
atom_modify map array
read_data bpm.data
bond_style bpm/rotational break no smooth no
bond_coeff 1 2e8 2e8 1e-3 1e-3 1 1 1 1 0 0 0 0
fix 1 all nve/bpm/sphere
velocity all create 1e16 1 loop geom
timestep 2e-8
thermo 100000
run {steps}
"""
# ghost cutoff for both styles: 1.25 x the longest bond, the margin the docs recommend (a
# grain needs all its bonded partners; a larger cutoff only adds ghosts, whose per-ghost
# work differs between the two styles)
longest = max(np.linalg.norm(centre[b.split()[2]] - centre[b.split()[3]]) for b in bonds)
cut = 1.25 * longest


BALANCE = "run 100\nbalance 1.0 shift xyz 10 1.0 weight time 1.0\nrun {steps}\n"


def bond_time(script, nranks, balance=False):
    if balance:
        script = script.replace("run {steps}\n", BALANCE)
    with open(f"{work}/in.bench", "w") as f:
        f.write(script.format(cut=cut, steps=args.steps))
    cmd = [f"{build}/lmp", "-in", "in.bench", "-log", "none", "-screen", f"screen{nranks}.txt"]
    subprocess.run(benchkit.launch(cmd, nranks), cwd=work, capture_output=True, text=True, env=env)
    text = open(f"{work}/screen{nranks}.txt").read()
    # the timed run is the last one
    m = re.findall(r"^Bond\s*\|\s*(\S+)\s*\|\s*(\S+)\s*\|\s*(\S+)", text, re.M)
    loop = re.findall(r"Loop time of (\S+)", text)
    if not m:
        raise SystemExit(text[-3000:])
    return float(m[-1][1]), float(loop[-1])    # average Bond time over ranks


nb = len(bonds)
print(f"{args.grains} grains, {nb} bonds, {args.steps} steps, {os.cpu_count()} cores; "
      f"ghost cutoff {cut * 1e3:.1f} mm (1.25 x the longest bond); median of {args.repeat}\n")
print("| ranks | rbsn/aniso | bpm/rotational | ratio |")
print("|---|---|---|---|")
loops = []
for rk in args.ranks.split(","):
    nr, bal = int(rk.rstrip("b")), rk.endswith("b")
    t = {"rbsn/aniso": [], "bpm/rotational": [], "ti": []}
    for rep in range(args.repeat):
        t["rbsn/aniso"].append(bond_time(RBSN, nr, bal))
        t["ti"].append(bond_time(RBSN_TI, nr, bal))
        t["bpm/rotational"].append(bond_time(BPM, nr, bal))
    nr = f"{nr}, balanced by time" if bal else nr
    loops.append((nr, *(1e3 * statistics.median(x[1] for x in t[k]) / args.steps
                        for k in ("rbsn/aniso", "ti", "bpm/rotational"))))
    del t["ti"]
    res, cell = {}, {}
    for k, v in t.items():
        tb = statistics.median(x[0] for x in v)
        res[k] = nb * args.steps / tb
        cell[k] = f"{res[k]:.2e} bond-steps/s (Bond {tb:.2f} s)"
    print(f"| {nr} | {cell['rbsn/aniso']} | {cell['bpm/rotational']} | "
          f"{res['rbsn/aniso'] / res['bpm/rotational']:.2f} |")

print("\n| ranks | whole step (ms): rbsn/aniso | rbsn/aniso + fictitious-stress | bpm/rotational | "
      "bpm over rbsn + fictitious |")
print("|---|---|---|---|---|")
for nr, a, b, c in loops:
    print(f"| {nr} | {a:.2f} | {b:.2f} | {c:.2f} | {c / b:.2f} |")
