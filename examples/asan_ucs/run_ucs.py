#!/usr/bin/python3
"""Unconfined compression of Asan gneiss at several loading angles (examples/asan_ucs).

For each beta (angle between the load axis z and the cleavage-plane normal) ldem-voronoi
writes the 54 x 135 mm, ~1000-grain cylinder with the cleavage normal turned by beta about
y, and LAMMPS runs in.asan_ucs.  Runs go side by side, one MPI rank each, on --jobs cores
(or each run on --np ranks).  Prints E and UCS beside the theory and writes
out/ucs_results.json, out/ucs_curves.png (stress-strain curves) and out/ucs_vs_beta.png
(E(beta) and UCS(beta) against the TI formula and Jaeger's plane-of-weakness curve).

  examples/asan_ucs/run_ucs.py --build build                 # beta = 0, 15, ..., 90
  examples/asan_ucs/run_ucs.py --build build --beta 30 --np 2
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))

# Asan gneiss (Table 1 of the paper; physics.md 4.3 and 5)
RHO = 2500.0
E1, E2, G12, NU12 = 54.4e9, 68.3e9, 17.1e9, 0.2
C_BOND, PHI_BOND = 59.8e6, math.radians(21.9)
C_CLEAV, PHI_CLEAV = 57.6e6, 0.0
C0_BOND = 2 * C_BOND * math.cos(PHI_BOND) / (1 - math.sin(PHI_BOND))    # 176.98 MPa


def rebound_velocity(stress, beta_deg):
    """Particle velocity of an elastic wave that releases `stress`: sigma / (rho c), with
    c = sqrt(E(beta) / rho) (bar wave speed)."""
    return stress / math.sqrt(RHO * E_theory(beta_deg))


def E_theory(beta_deg):
    """Apparent Young's modulus of the TI solid at beta from the plane normal (physics.md 4.4)."""
    b = math.radians(beta_deg)
    c, s = math.cos(b), math.sin(b)
    return 1.0 / (c**4 / E1 + s**4 / E2 + (1.0 / G12 - 2 * NU12 / E1) * s * s * c * c)


def ucs_jaeger(beta_deg, C0):
    """Jaeger's single plane of weakness in uniaxial compression (physics.md 5)."""
    b = math.radians(beta_deg)
    if b <= PHI_CLEAV or b >= math.pi / 2:
        return C0
    den = (1 - math.tan(PHI_CLEAV) / math.tan(b)) * math.sin(2 * b)
    return min(C0, 2 * C_CLEAV / den) if den > 0 else C0


def run_one(build, beta, seed, grains, np_, extra, env):
    tag = f"b{beta:g}"
    data = os.path.join(OUT, f"asan_{tag}.data")
    gen = subprocess.run([os.path.join(build, "ldem-voronoi"), "--cylinder", "0.054", "0.135",
                          "--grains", str(grains), "--seed", str(seed), "--lloyd", "10",
                          "--density", "2500", "--cleavage-angle", f"{beta:g}",
                          "--cleavage-axis", "y", "--quiet", "-o", data],
                         capture_output=True, text=True, env=env)
    if gen.returncode:
        raise RuntimeError(gen.stdout + gen.stderr)
    cmd = [os.path.join(build, "lmp"), "-in", os.path.join(here, "in.asan_ucs"),
           "-var", "data", data, "-var", "beta", f"{beta:g}", "-var", "tag", tag,
           "-log", f"log.{tag}", "-screen", "none"]
    for k, v in extra:
        cmd += ["-var", k, v]
    if np_ > 1:
        cmd = ["mpirun", "-np", str(np_), "--oversubscribe"] + cmd
    t0 = time.time()
    run = subprocess.run(cmd, cwd=OUT, capture_output=True, text=True, env=env)
    wall = time.time() - t0
    log = open(os.path.join(OUT, f"log.{tag}")).read() if os.path.exists(
        os.path.join(OUT, f"log.{tag}")) else ""
    m = re.search(r"^UCS beta \S+ E (\S+) GPa UCS (\S+) MPa broken_tension (\d+) broken_shear "
                  r"(\d+) intact (\d+) steps (\d+) strain_end (\S+) vmax (\S+) escaped (\d+)", log, re.M)
    if run.returncode or not m:
        raise RuntimeError(f"beta {beta}: LAMMPS failed\n{run.stdout[-2000:]}{run.stderr[-2000:]}"
                           f"{log[-2000:]}")
    curve = np.genfromtxt(os.path.join(OUT, f"ucs_{tag}.csv"), delimiter=",", names=True)
    return dict(beta=beta, E=float(m.group(1)) * 1e9, UCS=float(m.group(2)) * 1e6,
                broken_tension=int(m.group(3)), broken_shear=int(m.group(4)),
                intact=int(m.group(5)), steps=int(m.group(6)), vmax=float(m.group(8)),
                wall_s=wall, nprocs=np_, E_theory=E_theory(beta),
                # loading until the first rupture (samples every 100 steps); from then on
                # every rupture sends its elastic rebound through the grains
                vmax_prerupture=float(curve["vmax"][(curve["broken_tension"] +
                                                     curve["broken_shear"]) == 0].max()),
                escaped=int(m.group(9)),
                curve=dict(strain_gauge=curve["strain_gauge"].tolist(),
                           strain_platen=curve["strain_platen"].tolist(),
                           stress_MPa=curve["stress_MPa"].tolist()))


def plots(results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in results:
        ax.plot(np.array(r["curve"]["strain_gauge"]) * 1e3, r["curve"]["stress_MPa"],
                label=f"beta {r['beta']:g}")
    ax.set_xlabel("axial strain, gauge (1e-3)")
    ax.set_ylabel("axial stress (MPa)")
    ax.legend(fontsize=7)
    ax.set_title("Asan gneiss UCS, ~1000 grains (no grain splitting)")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "ucs_curves.png"), dpi=120)

    bb = np.linspace(0, 90, 181)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(bb, [E_theory(b) / 1e9 for b in bb], "k-", label="TI theory")
    a1.plot([r["beta"] for r in results], [r["E"] / 1e9 for r in results], "ro", label="GBM")
    a1.set_xlabel("beta (deg, load axis to cleavage normal)")
    a1.set_ylabel("apparent E (GPa)")
    a1.legend()
    C0 = max(r["UCS"] for r in results if r["beta"] in (0, 90)) if any(
        r["beta"] in (0, 90) for r in results) else C0_BOND
    a2.plot(bb, [ucs_jaeger(b, C0_BOND) / 1e6 for b in bb], "k--",
            label=f"Jaeger, C0 = {C0_BOND / 1e6:.0f} MPa (bond MC)")
    a2.plot(bb, [ucs_jaeger(b, C0) / 1e6 for b in bb], "b:",
            label=f"Jaeger, C0 = GBM at 0/90 ({C0 / 1e6:.0f} MPa)")
    a2.plot([r["beta"] for r in results], [r["UCS"] / 1e6 for r in results], "ro",
            label="GBM, no grain splitting")
    a2.set_xlabel("beta (deg)")
    a2.set_ylabel("UCS (MPa)")
    a2.set_ylim(0, 260)
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "ucs_vs_beta.png"), dpi=120)


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=os.path.join(here, "..", "..", "build"))
    ap.add_argument("--beta", type=float, nargs="*", default=[0, 15, 30, 45, 60, 75, 90])
    ap.add_argument("--np", type=int, default=1, help="MPI ranks per run")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--out", default=os.path.join(here, "out"))
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="extra LAMMPS variable for in.asan_ucs (repeatable)")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args()
    build = os.path.abspath(args.build)
    OUT = os.path.abspath(args.out)
    os.makedirs(OUT, exist_ok=True)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               LD_LIBRARY_PATH=build)
    jobs = max(1, args.jobs // args.np)
    t0 = time.time()
    with cf.ThreadPoolExecutor(jobs) as ex:
        futs = [ex.submit(run_one, build, b, args.seed, args.grains, args.np, args.var, env)
                for b in args.beta]
        results = [f.result() for f in futs]
    total = time.time() - t0
    print(f"{'beta':>5} {'E GPa':>8} {'TI GPa':>8} {'err %':>6} {'UCS MPa':>8} "
          f"{'Jaeger*':>8} {'tension':>7} {'shear':>6} {'vmax m/s':>8} {'wall s':>7}")
    for r in results:
        err = 100 * (r["E"] / r["E_theory"] - 1)
        print(f"{r['beta']:5g} {r['E'] / 1e9:8.2f} {r['E_theory'] / 1e9:8.2f} {err:6.2f} "
              f"{r['UCS'] / 1e6:8.1f} {ucs_jaeger(r['beta'], C0_BOND) / 1e6:8.1f} "
              f"{r['broken_tension']:7d} {r['broken_shear']:6d} {r['vmax']:8.2f} "
              f"{r['wall_s']:7.1f}")
    print(f"* Jaeger's plane of weakness (cleavage c = 57.6 MPa, phi = 0) with C0 = "
          f"{C0_BOND / 1e6:.2f} MPa (bond Mohr-Coulomb); grains do not split in this model yet")
    print(f"total {total:.1f} s on {jobs} job(s) x {args.np} rank(s); output in {OUT}")
    with open(os.path.join(OUT, "ucs_results.json"), "w") as f:
        json.dump(dict(results=results, total_s=total, jobs=jobs, np=args.np), f)
    if not args.no_plot:
        plots(results)
    return results


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
