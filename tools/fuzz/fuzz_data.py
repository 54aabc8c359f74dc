#!/usr/bin/python3
"""Fuzz the LDEM data-file reader: mutated data files through read_data (+ run 0).

Each case takes a valid data file (a cube lattice, written independently of the
pre-processor, and a small Voronoi box from ldem-voronoi), applies one or two random
mutations (a line deleted, duplicated or truncated, two lines swapped, a header count
changed by one, a number replaced by 0, -1, 1e300, 1e-300, nan, inf, a huge integer or a
word) and runs LAMMPS on it.  Every run must end either normally or with a LAMMPS ERROR
message within the time limit; a signal, a run without an ERROR line and a non-zero
status, a hang or a sanitizer report is a finding (fuzzlib.py), and its input is kept in
OUT/findings/.

    fuzz_data.py --build build --cases 2000 --out fuzz_out [--seed 1]
"""
import os
import random
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "unittest", "python"))
sys.path.insert(0, HERE)
from fuzzlib import Tally, arguments, run_case  # noqa: E402

SCRIPT = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.05
special_bonds lj 0 1 1 coul 0 1 1
read_data case.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces fix LDEM_GRAINS records "Bond Records"
bond_style rbsn/aniso
bond_coeff * 1e10
fix fs all fictitious-stress 30e9 70e9 20e9 0.2 0.3
fix 1 all nve/grain
timestep 1e-8
run 10 post no
"""

VALUES = ["0", "-1", "1e300", "1e-300", "nan", "inf", "-inf", "99999999999", "abc", "0.5", "-0.5",
          "3", "1e-9"]


def mutate(lines, rng):
    lines = list(lines)
    kind = rng.choice(["delete", "duplicate", "truncate", "swap", "header", "value", "value",
                       "value"])
    body = [i for i, l in enumerate(lines) if l.strip() and not l[0].isalpha()]
    i = rng.choice(body)
    if kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "truncate":
        lines[i] = lines[i][:rng.randrange(max(len(lines[i]), 1))]
    elif kind == "swap":
        j = rng.choice(body)
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "header":
        heads = [k for k, l in enumerate(lines[:20]) if re.match(r"^\s*\d+\s+[a-z]", l)]
        k = rng.choice(heads)
        w = lines[k].split(None, 1)
        lines[k] = f"{int(w[0]) + rng.choice([-1, 1])} {w[1]}"
    else:
        w = lines[i].split()
        if w:
            w[rng.randrange(len(w))] = rng.choice(VALUES)
            lines[i] = " ".join(w)
    return lines, kind


def main():
    args, build, out, work = arguments(__doc__, 2000, "fuzz_out", 30.0)
    from ldemtest import cube_lattice
    subprocess.run([f"{build}/ldem-voronoi", "--box", "0.02", "0.02", "0.02", "--grains", "30",
                    "--seed", "3", "--quiet", "-o", os.path.join(out, "vor.data")], check=True)
    bases = {"lattice": cube_lattice(3, 2, 2, a=0.01).split("\n"),
             "voronoi": open(os.path.join(out, "vor.data")).read().split("\n")}
    with open(os.path.join(work, "in.case"), "w") as f:
        f.write(SCRIPT)
    env = dict(os.environ, LD_LIBRARY_PATH=build)
    rng = random.Random(args.seed)
    tally = Tally(out)
    for case in range(args.cases):
        base = rng.choice(sorted(bases))
        lines, kind = mutate(bases[base], rng)
        if rng.random() < 0.3:
            lines, k2 = mutate(lines, rng)
            kind += "+" + k2
        text = "\n".join(lines)
        with open(os.path.join(work, "case.data"), "w") as f:
            f.write(text)
        verdict, output = run_case([f"{build}/lmp", "-in", "in.case", "-log", "none"], work,
                                   args.timeout, "ERROR", env)

        def save(path, text=text):
            with open(path + f"_{base}.data", "w") as f:
                f.write(text)
        tally.add(case, kind, verdict, output, save)
    return tally.finish(cases=args.cases, seed=args.seed, fuzzer="data")


if __name__ == "__main__":
    sys.exit(main())
