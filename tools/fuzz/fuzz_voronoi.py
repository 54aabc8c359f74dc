#!/usr/bin/python3
"""Fuzz ldem-voronoi's command line: random option lists, valid and not.

Each case starts from a valid command (a box or a cylinder, a grain count, an output
file) and changes it: options added with values drawn from valid, borderline and invalid
pools (0, negative, nan, inf, 1e300, 1e-300, words, empty), options removed, duplicated,
reordered, or their last value dropped.  A case passes when ldem-voronoi exits 0 with a
data file that holds no nan or inf, or exits non-zero with its "ldem-voronoi: ERROR"
message; a signal, a status without the message, a hang, a data file with nan/inf or a
sanitizer report is a finding (fuzzlib.py).

The value pools keep valid specimens small (at most a few thousand grains), so that a
legitimately long tessellation is not taken for a hang; large counts are checked one by
one in test_voronoi_cli.py (the count limit, and running out of memory).

    fuzz_voronoi.py --build build --cases 1000 --out fuzz_voronoi [--seed 1]
"""
import os
import random
import re
import shlex
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from fuzzlib import Tally, arguments, run_case  # noqa: E402

BAD = ["0", "-1", "nan", "inf", "-inf", "1e300", "1e-300", "abc", "", "1x", "0x10"]
LENGTH = ["0.02", "0.03", "0.05", "1e-9", "1e-3"] + BAD
SIZE = ["0.005", "0.01", "0.02", "0.1"] + BAD
COUNT = ["2", "3", "10", "30", "100", "500", "1", "2.5", "100000001"] + BAD
SMALL = ["1", "2", "3", "5", "8"] + BAD
ANGLE = ["0", "30", "45", "90", "180", "200", "360", "400", "-30"] + BAD
OPTIONS = {
    "--box": [LENGTH, LENGTH, LENGTH],
    "--cylinder": [LENGTH, LENGTH],
    "--sides": [["3", "6", "32", "2", "100001"] + BAD],
    "--prism": [["equal-area", "inscribed", "round"] + BAD],
    "--grains": [COUNT],
    "--grain-size": [SIZE],
    "--lattice": [SMALL, SMALL, SMALL],
    "--grade": [["0.01", "0", "0.5"] + BAD, ["0.01", "0.02"] + BAD, ["0.01", "0.02", "0"] + BAD,
                ["0.005", "0.01"] + BAD, ["2", "3", "1", "0.5"] + BAD],
    "--seed": [["0", "1", "7", "4294967296"] + BAD],
    "--lloyd": [["0", "1", "5", "20"] + BAD],
    "--density": [["2700", "1"] + BAD],
    "--cleavage-dip": [ANGLE],
    "--cleavage-dipdir": [ANGLE],
    "--cleavage-angle": [ANGLE],
    "--cleavage-axis": [["x", "y", "z"] + BAD],
    "--cleavage-scatter": [ANGLE],
    "--types": [["1", "2", "3", "1001"] + BAD],
    "--type-fractions": [["0.5,0.5", "1", "0.2,0.3,0.5", ",", "1,,2", "-1,2"] + BAD],
    "--threads": [["0", "1", "2", "1025"] + BAD],
    "--vtk": [["g.vtu", "out.data", "/nonexistent/x.vtu"]],
    "-o": [["out.data", "/nonexistent/out.data", ""]],
    "-q": [],
}


def option(name, rng):
    return [name] + [rng.choice(pool) for pool in OPTIONS[name]]


def command(rng):
    """A list of option groups: a valid base, then changed."""
    groups = [["--box", "0.02", "0.03", "0.02"] if rng.random() < 0.6 else
              ["--cylinder", "0.02", "0.04"],
              ["--grains", rng.choice(["20", "50", "200"])], ["-o", "out.data"], ["-q"]]
    kinds = []
    for _ in range(rng.randint(1, 4)):
        k = rng.choice(["add", "add", "add", "remove", "duplicate", "drop-value", "shuffle"])
        kinds.append(k)
        if k == "add":
            groups.insert(rng.randrange(len(groups) + 1), option(rng.choice(sorted(OPTIONS)), rng))
        elif k == "remove" and groups:
            del groups[rng.randrange(len(groups))]
        elif k == "duplicate" and groups:
            groups.append(list(rng.choice(groups)))
        elif k == "drop-value" and groups:
            g = rng.choice(groups)
            if len(g) > 1:
                g.pop()
        elif k == "shuffle":
            rng.shuffle(groups)
    return [a for g in groups for a in g], "+".join(kinds)


def main():
    args, build, out, work = arguments(__doc__, 1000, "fuzz_voronoi", 60.0)
    rng = random.Random(args.seed)
    tally = Tally(out)
    for case in range(args.cases):
        argv, kind = command(rng)
        for f in ("out.data", "g.vtu"):
            if os.path.exists(os.path.join(work, f)):
                os.remove(os.path.join(work, f))
        verdict, output = run_case([f"{build}/ldem-voronoi"] + argv, work, args.timeout,
                                   "ldem-voronoi: ERROR")
        if verdict == "ok":
            # a written specimen must be a number-clean data file
            outs = [argv[i + 1] for i in range(len(argv) - 1) if argv[i] in ("-o", "--output")]
            path = os.path.join(work, outs[-1]) if outs else None
            if path and os.path.exists(path):
                with open(path) as f:
                    text = f.read()
                if re.search(r"(?<![A-Za-z])[-+]?(nan|inf)(?![A-Za-z])", text, re.I):
                    verdict, output = "finding", "exit 0 with nan/inf in the data file"

        def save(path, argv=argv):
            with open(path + ".cmd", "w") as f:
                f.write("ldem-voronoi " + " ".join(shlex.quote(a) for a in argv) + "\n")
        tally.add(case, kind, verdict, output, save)
    return tally.finish(cases=args.cases, seed=args.seed, fuzzer="voronoi")


if __name__ == "__main__":
    sys.exit(main())
