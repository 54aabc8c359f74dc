#!/usr/bin/python3
"""Error against run time of the Asan gneiss UCS test at several resolutions.

For each grain count, run_ucs.py runs beta = 0, 15, ..., 90 (seed 1, grain splitting on)
in OUT/g<N>; this script then plots, against the wall time of the seven runs, the mean and
largest relative error of UCS(beta) against Jaeger's curve (C0 from each resolution's own
0 and 90 degree results) and of E(beta) against the TI formula, and writes
OUT/resolution.json and OUT/resolution.png.

  examples/asan_ucs/resolution.py --build build --grains 500 1000 4000 --out res
  examples/asan_ucs/resolution.py --build build --grains 500 1000 4000 --out res --collect
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, here)
import run_ucs  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
    ap.add_argument("--grains", type=int, nargs="*", default=[500, 1000, 4000])
    ap.add_argument("--out", default=os.path.join(here, "resolution"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--collect", action="store_true", help="only read finished runs")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    rows = []
    for n in args.grains:
        d = os.path.join(out, f"g{n}")
        cmd = [sys.executable, os.path.join(here, "run_ucs.py"), "--build", args.build,
               "--grains", str(n), "--out", d, "--jobs", str(args.jobs), "--no-plot"]
        if args.collect:
            cmd.append("--collect")
        subprocess.run(cmd, check=True)
        with open(os.path.join(d, "ucs_results.json")) as f:
            res = json.load(f)
        C0 = res["C0"]
        eu = [abs(r["UCS"] / run_ucs.ucs_jaeger(r["beta"], C0) - 1) for r in res["results"]]
        ee = [abs(r["E"] / r["E_theory"] - 1) for r in res["results"]]
        wall = sum(r["wall_s"] for r in res["results"])
        rows.append(dict(grains=n, wall_s=wall, ucs_err_mean=float(np.mean(eu)),
                         ucs_err_max=float(np.max(eu)), E_err_mean=float(np.mean(ee)),
                         E_err_max=float(np.max(ee)), C0=C0,
                         ucs=[r["UCS"] for r in res["results"]],
                         beta=[r["beta"] for r in res["results"]]))
    print(f"{'grains':>7} {'wall s':>8} {'UCS err mean':>12} {'max':>6} {'E err mean':>10} {'max':>6}")
    for r in rows:
        print(f"{r['grains']:7d} {r['wall_s']:8.0f} {100 * r['ucs_err_mean']:11.1f}% "
              f"{100 * r['ucs_err_max']:5.1f}% {100 * r['E_err_mean']:9.2f}% {100 * r['E_err_max']:5.2f}%")
    with open(os.path.join(out, "resolution.json"), "w") as f:
        json.dump(rows, f, indent=1)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    w = [r["wall_s"] for r in rows]
    ax.loglog(w, [100 * r["ucs_err_mean"] for r in rows], "ro-", label="UCS vs Jaeger, mean")
    ax.loglog(w, [100 * r["ucs_err_max"] for r in rows], "r^--", label="UCS vs Jaeger, max")
    ax.loglog(w, [100 * r["E_err_mean"] for r in rows], "bo-", label="E vs TI, mean")
    ax.loglog(w, [100 * r["E_err_max"] for r in rows], "b^--", label="E vs TI, max")
    for r in rows:
        ax.annotate(f"{r['grains']}", (r["wall_s"], 100 * r["ucs_err_mean"]),
                    textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("wall time of the 7 runs (s, one core each, two side by side)")
    ax.set_ylabel("relative error over beta = 0...90 (%)")
    ax.set_title("Asan gneiss UCS, seed 1, grain splitting")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "resolution.png"), dpi=120)


if __name__ == "__main__":
    main()
