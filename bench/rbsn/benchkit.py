"""Shared pieces of the overhead benchmarks in bench/rbsn (not a benchmark itself):
a Voronoi box of N grains and one timed LAMMPS run read from LAMMPS' own breakdown."""
import argparse
import os
import re
import shutil
import subprocess
import tempfile


def arguments():
    """The options every overhead benchmark takes: --build, --grains, --steps, --repeat."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--grains", type=int, default=10000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    return ap


def edge(grains):
    """Edge (m) of a box of `grains` Voronoi grains of the benchmarks' mean size
    (0.05 m per 1000 grains)."""
    return 0.05 * (grains / 1000) ** (1 / 3)


def box(build, grains, prefix):
    """ldem-voronoi box of `grains` grains (seed 1) in a fresh directory.
    Returns (env, work directory, box edge L)."""
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               LD_LIBRARY_PATH=build)
    work = tempfile.mkdtemp(prefix=prefix)
    L = edge(grains)
    subprocess.run([f"{build}/ldem-voronoi", "--box", str(L), str(L), str(L), "--grains",
                    str(grains), "--seed", "1", "--quiet", "-o", "g.data"], cwd=work,
                   check=True, env=env)
    return env, work, L


def head(L):
    """Input lines up to read_data of g.data."""
    return f"""units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff {0.4 * L}
special_bonds lj 0 1 1 coul 0 1 1
read_data g.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
"""


def pinned(cmd):
    """A single-rank command pinned to the first core it may use (taskset), so that
    every case of a comparison runs on the same core: the two cores of the VM these tables
    were measured on differ by up to 1.6x, and an unpinned run lands on either."""
    if not (shutil.which("taskset") and hasattr(os, "sched_getaffinity")):
        return cmd
    return ["taskset", "-c", str(min(os.sched_getaffinity(0)))] + cmd


def launch(cmd, nprocs):
    """`cmd` on `nprocs` MPI ranks, or pinned to one core for a single rank."""
    return ["mpirun", "-np", str(nprocs), "--oversubscribe"] + cmd if nprocs > 1 else pinned(cmd)


def timing(build, env, work, script, nprocs=1):
    """Run `script`; returns LAMMPS' Bond and Modify times and the loop time (s)."""
    with open(f"{work}/in.b", "w") as f:
        f.write(script)
    cmd = [f"{build}/lmp", "-in", "in.b", "-log", "none", "-screen", "screen.txt"]
    subprocess.run(launch(cmd, nprocs), cwd=work, check=True, env=env, capture_output=True)
    text = open(f"{work}/screen.txt").read()
    get = lambda name: float(re.search(rf"^{name}\s*\|\s*\S+\s*\|\s*(\S+)", text, re.M).group(1))
    loop = float(re.search(r"Loop time of (\S+)", text).group(1))
    return get("Bond"), get("Modify"), loop
