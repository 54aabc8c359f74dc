#!/usr/bin/python3
"""Fuzz the restart reader: mutated LDEM restart files through read_restart (+ 5 steps).

The base restart file is written by a short run of a 40-grain Voronoi box pulled apart:
breakable bonds (some broken, with contact history), fix fictitious-stress with the
symmetric force (weight vectors in the bond records), fix cleavage-split (split grains,
its counters in the file) and fix nve/grain.  Each case applies one or two binary
mutations (bytes flipped, a random 8-byte word replaced by nan, inf, -1, 0, 1e300 or a
huge integer, a 4-byte integer replaced, a block zeroed, deleted or duplicated, the file
truncated) and runs read_restart, re-specifies the fixes and runs 5 steps.  Two thirds of
the mutations fall into the per-atom part of the file (its last 80 %: grains, polyhedra,
bond records), the rest anywhere.  Verdicts as in fuzzlib.py; findings are kept in
OUT/findings/.

    fuzz_restart.py --build build --cases 1000 --out fuzz_restart [--seed 1]
"""
import os
import random
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fuzzlib import Tally, arguments, run_case  # noqa: E402

HEAD = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify vel yes cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
"""
FIXES = """bond_coeff * 3e10 sigma_t 1e6 c 3e6 phi 25 kc 1e9 phi_r 20
fix fs all fictitious-stress 30e9 70e9 20e9 0.2 0.3 force symmetric
fix split all cleavage-split 1e6 2e6 20 every 2
fix nve all nve/grain
timestep 2e-8
"""
BASE = HEAD + """read_data vor.data fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces fix LDEM_GRAINS records "Bond Records" extra/bond/per/atom 16 extra/special/per/atom 32
bond_style rbsn/aniso
""" + FIXES + """variable vx atom 300*(x-0.01)
variable vz atom 200*(z-0.01)
velocity all set v_vx 0 v_vz units box
compute frac all rbsn/fracture
thermo_style custom step atoms bonds c_frac[3] f_split[1] f_split[2]
run 60
write_restart base.restart
"""
CASE = "read_restart case.restart\ncomm_modify vel yes cutoff 0.02\n" + FIXES + "run 5 post no\n"

WORDS = [float("nan"), float("inf"), -1.0, 0.0, 1e300, 2.0 ** 62, -2.0 ** 31, 1e-300, 3.0]
INTS = [-1, 0, 2 ** 31 - 1, -2 ** 31, 7, 1 << 20]


def mutate(data, rng):
    b = bytearray(data)
    n = len(b)
    lo = int(0.2 * n) if rng.random() < 2 / 3 else 0
    pos = rng.randrange(lo, n)
    kind = rng.choice(["flip", "flip", "double", "double", "int", "zero", "delete",
                       "duplicate", "truncate"])
    if kind == "flip":
        for _ in range(rng.randint(1, 4)):
            p = rng.randrange(lo, n)
            b[p] ^= rng.randrange(1, 256)
    elif kind == "double" and pos + 8 <= n:
        b[pos:pos + 8] = struct.pack("<d", rng.choice(WORDS))
    elif kind == "int" and pos + 4 <= n:
        b[pos:pos + 4] = struct.pack("<i", rng.choice(INTS))
    elif kind == "zero":
        k = rng.choice([8, 64, 256])
        b[pos:pos + k] = bytes(len(b[pos:pos + k]))
    elif kind == "delete":
        del b[pos:pos + rng.choice([1, 8, 64])]
    elif kind == "duplicate":
        k = rng.choice([8, 64])
        b[pos:pos] = b[pos:pos + k]
    else:
        kind = "truncate"
        del b[pos:]
    return bytes(b), kind


def main():
    args, build, out, work = arguments(__doc__, 1000, "fuzz_restart", 10.0)
    env = dict(os.environ, LD_LIBRARY_PATH=build)
    subprocess.run([f"{build}/ldem-voronoi", "--box", "0.02", "0.02", "0.02", "--grains", "40",
                    "--seed", "5", "--cleavage-scatter", "60", "--quiet", "-o",
                    os.path.join(work, "vor.data")], check=True)
    with open(os.path.join(work, "in.base"), "w") as f:
        f.write(BASE)
    res = subprocess.run([f"{build}/lmp", "-in", "in.base", "-log", "base.log"], cwd=work,
                         capture_output=True, text=True, env=env)
    if res.returncode != 0:
        print(res.stdout[-3000:] + res.stderr[-2000:])
        return 2
    # the base state must hold what the fuzzing is for: broken bonds and split grains
    last = [l.split() for l in res.stdout.splitlines() if l.strip().startswith("60 ")][-1]
    broken, splits = float(last[3]), float(last[4]) + float(last[5])
    print(f"base restart: {last[1]} grains, {last[2]} bonds, {broken:g} broken, {splits:g} splits")
    assert broken > 0 and splits > 0, last
    base = open(os.path.join(work, "base.restart"), "rb").read()
    with open(os.path.join(work, "in.case"), "w") as f:
        f.write(CASE)
    # the unmutated file must run
    with open(os.path.join(work, "case.restart"), "wb") as f:
        f.write(base)
    verdict, output = run_case([f"{build}/lmp", "-in", "in.case", "-log", "none"], work,
                               args.timeout, "ERROR", env)
    if verdict != "ok":
        print(output[-3000:])
        return 2
    rng = random.Random(args.seed)
    tally = Tally(out)
    for case in range(args.cases):
        data, kind = mutate(base, rng)
        if rng.random() < 0.3:
            data, k2 = mutate(data, rng)
            kind += "+" + k2
        with open(os.path.join(work, "case.restart"), "wb") as f:
            f.write(data)
        verdict, output = run_case([f"{build}/lmp", "-in", "in.case", "-log", "none"], work,
                                   args.timeout, "ERROR", env)

        def save(path, data=data):
            with open(path + ".restart", "wb") as f:
                f.write(data)
        tally.add(case, kind, verdict, output, save)
    return tally.finish(cases=args.cases, seed=args.seed, fuzzer="restart",
                        base_bytes=len(base))


if __name__ == "__main__":
    sys.exit(main())
