#!/usr/bin/python3
"""The 1000-grain Asan UCS example (examples/asan_ucs) under several time-step settings,
side by side: wall time and steps of every run, and how far its modulus and peak move from
the reference setting (the first).  Each run on one core (--jobs runs at a time).
Prints the Markdown table of doc/performance.md (block ucs).

    bench/ucs/ucs_timestep.py --build build [--seed 1] [--jobs 2] [--beta 0 45 ...]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN_UCS = os.path.join(ROOT, "examples", "asan_ucs", "run_ucs.py")

# (label, in.asan_ucs variables): the first is the reference
FOLLOW = [("dtmode", "follow"), ("dtfac", "0.8")]
SETTINGS = [
    ("follow 0.8 / 0.25, one speed: fix grain/timestep, 0.8 x present state, 0.25 x once bonds "
     "broke, platens at vplaten throughout (the default until 2026-12-20)",
     FOLLOW + [("dtfac_frac", "0.25"), ("vfast", "1")]),
    ("follow 0.8 / 0.25, elastic loading at 4 x vplaten",
     FOLLOW + [("dtfac_frac", "0.25"), ("vfast", "4")]),
    ("follow 0.8 / 0.5, one speed", FOLLOW + [("dtfac_frac", "0.5"), ("vfast", "1")]),
    ("follow 0.8 / 0.5, elastic loading at 4 x vplaten (the default)",
     FOLLOW + [("dtfac_frac", "0.5"), ("vfast", "4")]),
    ("follow 0.8 / 0.5, elastic loading at 8 x vplaten",
     FOLLOW + [("dtfac_frac", "0.5"), ("vfast", "8")]),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--beta", type=float, nargs="*", default=[0, 15, 30, 45, 60, 75, 90])
    ap.add_argument("--out", default=None)
    ap.add_argument("--collect", default=None, metavar="OUT",
                    help="print the tables again from the runs of an earlier invocation in OUT")
    args = ap.parse_args()
    out = args.collect or args.out or tempfile.mkdtemp(prefix="ldem_ucs_dt_")
    res = []
    for k, (label, var) in enumerate(SETTINGS):
        d = os.path.join(out, f"s{k}")
        if args.collect:
            with open(os.path.join(d, "ucs_results.json")) as f:
                res.append({r["beta"]: r for r in json.load(f)["results"]})
            continue
        cmd = [sys.executable, RUN_UCS, "--build", args.build, "--seeds", str(args.seed),
               "--jobs", str(args.jobs), "--out", d, "--no-plot", "--beta"] + \
              [f"{b:g}" for b in args.beta]
        for name, value in var:
            cmd += ["--var", name, value]
        print(f"[ucs_timestep] {label}", file=sys.stderr, flush=True)
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode:
            raise SystemExit(f"{label} failed:\n{run.stdout[-3000:]}{run.stderr[-3000:]}")
        with open(os.path.join(d, "ucs_results.json")) as f:
            res.append({r["beta"]: r for r in json.load(f)["results"]})

    ref = res[0]
    print(f"Seed {args.seed}, {len(args.beta)} angles, {args.jobs} runs side by side, each on one "
          "core. Times are LAMMPS' wall time per run (the specimen's generation excluded); "
          "dE, dUCS: largest deviation from the first setting over the angles.\n")
    print("| setting | total s | per run s (min-max) | steps (min-max) | max dE | max dUCS | mean dUCS |")
    print("|---|---|---|---|---|---|---|")
    for (label, _), r in zip(SETTINGS, res):
        walls = [r[b]["wall_s"] for b in r]
        steps = [r[b]["steps"] for b in r]
        dE = max(abs(r[b]["E"] / ref[b]["E"] - 1) for b in r)
        dU = [r[b]["UCS"] / ref[b]["UCS"] - 1 for b in r]
        print(f"| {label} | {sum(walls):.0f} | {min(walls):.1f}-{max(walls):.1f} | "
              f"{min(steps)}-{max(steps)} | {100 * dE:.2f} % | {100 * max(map(abs, dU)):.2f} % | "
              f"{100 * sum(dU) / len(dU):+.2f} % |")
    print("\nPer angle (UCS MPa / wall s / steps):\n")
    print("| beta | " + " | ".join(f"setting {k + 1}" for k in range(len(SETTINGS))) + " |")
    print("|---" * (len(SETTINGS) + 1) + "|")
    for b in sorted(ref):
        print(f"| {b:g} | " + " | ".join(f"{r[b]['UCS'] / 1e6:.1f} / {r[b]['wall_s']:.1f} / "
                                          f"{r[b]['steps']}" for r in res) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
