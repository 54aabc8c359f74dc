#!/usr/bin/python3
"""LDEM demo: make the Asan gneiss specimen, load it into LAMMPS and report on it.

Run by `tools/ldem demo`.  Steps: ldem-voronoi writes a 54 x 135 mm cylinder of about
1000 Voronoi grains (10 Lloyd iterations); lmp (2 MPI ranks) reads it, prints grain and
bond statistics and the estimated critical time step, and compresses it quasi-statically
with the plain RBSN lattice (E_R = 68.3 GPa); the apparent modulus from the platen force
and the strain of a gauge in the middle quarter is printed beside E_R (the plain lattice
is elastically uniform: E = E_R, nu = 0).  The transversely isotropic response, fracture
and the UCS test come with later issues (see README.md).
"""
import argparse
import os
import re
import subprocess
import sys
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
ap.add_argument("--np", type=int, default=2)
ap.add_argument("--beta", type=float, default=30.0,
                help="angle (deg) between the load axis z and the cleavage-plane normal")
args = ap.parse_args()
build = os.path.abspath(args.build)
out = os.path.join(here, "out")
os.makedirs(out, exist_ok=True)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           LD_LIBRARY_PATH=build)

t0 = time.time()
gen = subprocess.run([os.path.join(build, "ldem-voronoi"), "--cylinder", "0.054", "0.135",
                      "--grains", "1000", "--seed", "1", "--cleavage-angle", str(args.beta),
                      "--cleavage-axis", "y", "-o", os.path.join(out, "asan.data")],
                     capture_output=True, text=True, env=env)
if gen.returncode:
    sys.exit(gen.stdout + gen.stderr)
print(gen.stdout.rstrip())
t1 = time.time()

cmd = [os.path.join(build, "lmp"), "-in", os.path.join(here, "in.asan_specimen"),
       "-var", "data", "asan.data", "-log", "log.lammps"]
if args.np > 1:
    cmd = ["mpirun", "-np", str(args.np), "--oversubscribe"] + cmd
run = subprocess.run(cmd, cwd=out, capture_output=True, text=True, env=env)
if run.returncode:
    sys.exit(run.stdout[-3000:] + run.stderr[-3000:])
t2 = time.time()
text = run.stdout

# gauge strain: least-squares fit of the grain displacements in the middle quarter
def atoms(path):
    rows = np.loadtxt(path, skiprows=9)
    return {int(r[0]): r[1:4] for r in rows}

ref = {}
with open(os.path.join(out, "asan.data")) as f:
    sec = None
    for line in f:
        s = line.split("#")[0].strip()
        if s in ("Atoms", "Bonds", "Grains", "Vertices", "Faces"):
            sec = s
            continue
        if sec == "Atoms" and s:
            w = s.split()
            ref[int(w[0])] = np.array([float(v) for v in w[5:8]])
new = atoms(os.path.join(out, "final.dump"))
z = np.array([p[2] for p in ref.values()])
H = z.max() - z.min()
ids = [i for i, p in ref.items() if abs(p[2] - z.mean()) < 0.125 * H]
X = np.array([ref[i] for i in ids])
U = np.array([new[i] - ref[i] for i in ids])
G = np.linalg.lstsq(np.hstack([X, np.ones((len(ids), 1))]), U, rcond=None)[0][:3].T
ezz, elat = G[2, 2], 0.5 * (G[0, 0] + G[1, 1])
stress = float(re.search(r"COMPRESSION stress (\S+)", text).group(1))

print()
for line in text.split("\n"):
    if line.startswith("SPECIMEN"):
        print(line)
E_R = 68.3e9
print(f"COMPRESSION gauge strain {ezz:.4e}, platen stress {stress / 1e6:.3f} MPa")
print(f"RESULT apparent E = {stress / ezz / 1e9:.2f} GPa (lattice E_R = {E_R / 1e9:.1f} GPa, "
      f"ratio {stress / ezz / E_R:.4f}); Poisson ratio {-elat / ezz:.4f} (plain lattice: 0)")
print(f"TIME pre-processor {t1 - t0:.1f} s, LAMMPS ({args.np} ranks) {t2 - t1:.1f} s; "
      f"output in {out}")
