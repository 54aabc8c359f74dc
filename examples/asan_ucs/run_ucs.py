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
  examples/asan_ucs/run_ucs.py --build build --seeds 1 2 3    # mean of three specimens
  examples/asan_ucs/run_ucs.py --build build --var split 0    # bonds only, no grain splitting

Jaeger's curve needs the intact strength C0: the mean of the model's own UCS at beta = 0
and 90 (where the cleavage plane cannot slip).  With --reference OUT/ucs_results.json of a
run without splitting, the table also gives Jaeger's curve with the model's intact strength
at each angle, min(UCS_nosplit(beta), 2 c / ((1 - tan(phi) cot(beta)) sin(2 beta))).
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

# Asan gneiss (Table 1 of the paper; formulas in doc/cleavage_split.md 1 and doc/validation.md)
RHO = 2500.0
E1, E2, G12, NU12, NU23 = 54.4e9, 68.3e9, 17.1e9, 0.2, 0.3
C_BOND, PHI_BOND = 59.8e6, math.radians(21.9)
C_CLEAV, PHI_CLEAV = 57.6e6, 0.0
C0_BOND = 2 * C_BOND * math.cos(PHI_BOND) / (1 - math.sin(PHI_BOND))    # 176.98 MPa


def rebound_velocity(stress, beta_deg):
    """Particle velocity of an elastic wave that releases `stress`: sigma / (rho c), with
    c = sqrt(E(beta) / rho) (bar wave speed)."""
    return stress / math.sqrt(RHO * E_theory(beta_deg))


def E_theory(beta_deg):
    """Apparent Young's modulus of the TI solid at beta from the plane normal:
    1/E = cos^4/E1 + sin^4/E2 + (1/G12 - 2 nu12/E1) sin^2 cos^2 (Lekhnitskii)."""
    b = math.radians(beta_deg)
    c, s = math.cos(b), math.sin(b)
    return 1.0 / (c**4 / E1 + s**4 / E2 + (1.0 / G12 - 2 * NU12 / E1) * s * s * c * c)


def uniaxial_strain(beta_deg, sigma=1.0):
    """Strain tensor (lab frame, z the load axis) of the TI solid under a uniaxial stress
    sigma along z (tension positive), the cleavage normal n = (sin beta, 0, cos beta) as
    ldem-voronoi --cleavage-axis y writes it.  eps[2, 2] sigma is 1/E(beta); 2 eps[0, 2]
    is the shear strain gamma_xz that the inclined isotropy plane adds (zero at 0 and 90)."""
    b = math.radians(beta_deg)
    S = np.zeros((6, 6))                      # Voigt compliance, axis 1 = the plane's normal
    S[0, 0], S[1, 1], S[2, 2] = 1 / E1, 1 / E2, 1 / E2
    S[0, 1] = S[1, 0] = S[0, 2] = S[2, 0] = -NU12 / E1
    S[1, 2] = S[2, 1] = -NU23 / E2
    S[3, 3], S[4, 4], S[5, 5] = 2 * (1 + NU23) / E2, 1 / G12, 1 / G12
    n = np.array([math.sin(b), 0.0, math.cos(b)])
    t = np.array([0.0, 1.0, 0.0])
    Q = np.array([n, t, np.cross(n, t)])      # rows: the material axes in the lab frame
    sm = Q @ np.diag([0.0, 0.0, sigma]) @ Q.T
    e = S @ np.array([sm[0, 0], sm[1, 1], sm[2, 2], sm[1, 2], sm[0, 2], sm[0, 1]])
    em = np.array([[e[0], e[5] / 2, e[4] / 2], [e[5] / 2, e[1], e[3] / 2],
                   [e[4] / 2, e[3] / 2, e[2]]])
    return Q.T @ em @ Q


def ucs_jaeger(beta_deg, C0):
    """Jaeger's single plane of weakness in uniaxial compression (doc/cleavage_split.md 1)."""
    b = math.radians(beta_deg)
    if b <= PHI_CLEAV or b >= math.pi / 2:
        return C0
    den = (1 - math.tan(PHI_CLEAV) / math.tan(b)) * math.sin(2 * b)
    return min(C0, 2 * C_CLEAV / den) if den > 0 else C0


def run_one(build, beta, seed, grains, np_, extra, env):
    tag = f"b{beta:g}_s{seed}"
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
    if run.returncode:
        raise RuntimeError(f"beta {beta}: LAMMPS failed\n{run.stdout[-2000:]}{run.stderr[-2000:]}")
    return parse_run(beta, seed, np_, wall)


def parse_run(beta, seed, np_, wall):
    """The results of one run from its log and CSV in OUT."""
    tag = f"b{beta:g}_s{seed}"
    log = open(os.path.join(OUT, f"log.{tag}")).read() if os.path.exists(
        os.path.join(OUT, f"log.{tag}")) else ""
    m = re.search(r"^UCS beta \S+ E (\S+) GPa UCS (\S+) MPa broken_tension (\d+) broken_shear "
                  r"(\d+) intact (\d+) steps (\d+) strain_end (\S+) vmax (\S+) escaped (\d+) "
                  r"dt_end \S+ split_tension (\S+) split_shear (\S+) grains (\d+)", log, re.M)
    if not m:
        raise RuntimeError(f"beta {beta}, seed {seed}: no result in log.{tag}\n{log[-2000:]}")
    if wall is None:
        t = re.search(r"Total wall time: (\d+):(\d+):(\d+)", log)
        wall = 3600 * int(t.group(1)) + 60 * int(t.group(2)) + int(t.group(3)) if t else float("nan")
    curve = np.genfromtxt(os.path.join(OUT, f"ucs_{tag}.csv"), delimiter=",", names=True)
    # the elastic part of the loading (20-50 % of the peak, before it): the gauge section's
    # shear compliance gamma_xz / sigma against TI theory (compression positive in the
    # CSV, tension in uniaxial_strain), and the shear force between the platens over the
    # axial one (median)
    s = curve["stress_MPa"]
    ipk = int(np.argmax(s))
    elastic = (s > 0.2 * s[ipk]) & (s < 0.5 * s[ipk]) & (np.arange(len(s)) < ipk)
    extra = dict(gamma_ratio=float("nan"), platen_shear=float("nan"))
    if "gamma_gauge" in curve.dtype.names and elastic.sum() > 2:
        g_th = -2 * uniaxial_strain(beta)[0, 2]
        if abs(g_th) > 1e-15:
            extra["gamma_ratio"] = float(np.polyfit(s[elastic] * 1e6, curve["gamma_gauge"][elastic],
                                                    1)[0] / g_th)
        extra["platen_shear"] = float(np.median(curve["shear_MPa"][elastic] / s[elastic]))
    # where the grains split: the largest |z| of a parent's centroid (the specimen is
    # centred on z = 0); and how many split up to the peak
    split_z = []
    dump = os.path.join(OUT, f"splits_{tag}.dump")
    if os.path.exists(dump):
        with open(dump) as f:
            entries = False
            for line in f:
                if line.startswith("ITEM:"):
                    entries = line.startswith("ITEM: ENTRIES")
                elif entries:
                    split_z.append(abs(float(line.split()[6])))
    extra["splits_to_peak"] = int((curve["split_tension"] + curve["split_shear"])[ipk])
    return dict(beta=beta, seed=seed, E=float(m.group(1)) * 1e9, UCS=float(m.group(2)) * 1e6,
                broken_tension=int(m.group(3)), broken_shear=int(m.group(4)),
                intact=int(m.group(5)), steps=int(m.group(6)), vmax=float(m.group(8)),
                wall_s=wall, nprocs=np_, E_theory=E_theory(beta),
                # loading until the first rupture (samples every 100 steps); from then on
                # every rupture sends its elastic rebound through the grains
                vmax_prerupture=float(curve["vmax"][(curve["broken_tension"] +
                                                     curve["broken_shear"]) == 0].max()),
                **extra, split_zmax=max(split_z, default=0.0),
                escaped=int(m.group(9)), split_tension=int(float(m.group(10))),
                split_shear=int(float(m.group(11))), grains_end=int(m.group(12)),
                curve=dict(strain_gauge=curve["strain_gauge"].tolist(),
                           strain_platen=curve["strain_platen"].tolist(),
                           stress_MPa=curve["stress_MPa"].tolist()))


def mean_by_beta(results, key):
    out = {}
    for r in results:
        out.setdefault(r["beta"], []).append(r[key])
    return {b: float(np.mean(v)) for b, v in out.items()}


def intact_strength(results):
    """C0 for Jaeger's curve: the mean UCS of the model at beta = 0 and 90."""
    ends = [r["UCS"] for r in results if r["beta"] in (0, 90)]
    return float(np.mean(ends)) if ends else C0_BOND


def plots(results, reference=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in results:
        if r["seed"] != results[0]["seed"]:
            continue
        ax.plot(np.array(r["curve"]["strain_gauge"]) * 1e3, r["curve"]["stress_MPa"],
                label=f"beta {r['beta']:g}")
    ax.set_xlabel("axial strain, gauge (1e-3)")
    ax.set_ylabel("axial stress (MPa)")
    ax.legend(fontsize=7)
    split = any(r["split_tension"] + r["split_shear"] for r in results)
    ax.set_title(f"Asan gneiss UCS, ~1000 grains, seed {results[0]['seed']}"
                 + (" (grains split)" if split else " (no grain splitting)"))
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "ucs_curves.png"), dpi=120)

    bb = np.linspace(0, 90, 181)
    betas = sorted(set(r["beta"] for r in results))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(bb, [E_theory(b) / 1e9 for b in bb], "k-", label="TI theory")
    a1.plot([r["beta"] for r in results], [r["E"] / 1e9 for r in results], "r.", alpha=0.5)
    Em = mean_by_beta(results, "E")
    a1.plot(betas, [Em[b] / 1e9 for b in betas], "ro", label="GBM (mean of seeds)")
    a1.set_xlabel("beta (deg, load axis to cleavage normal)")
    a1.set_ylabel("apparent E (GPa)")
    a1.legend()
    C0 = intact_strength(results)
    a2.plot(bb, [ucs_jaeger(b, C0) / 1e6 for b in bb], "b-",
            label=f"Jaeger, C0 = GBM at 0/90 ({C0 / 1e6:.0f} MPa)")
    if reference:
        rm = mean_by_beta(reference, "UCS")
        rb = sorted(rm)
        a2.plot(rb, [rm[b] / 1e6 for b in rb], "s--", color="0.5", mfc="none",
                label="GBM without grain splitting")
    a2.plot([r["beta"] for r in results], [r["UCS"] / 1e6 for r in results], "r.", alpha=0.5)
    Um = mean_by_beta(results, "UCS")
    a2.plot(betas, [Um[b] / 1e6 for b in betas], "ro",
            label="GBM" + (" with grain splitting" if split else "") + " (mean)")
    a2.set_xlabel("beta (deg)")
    a2.set_ylabel("UCS (MPa)")
    a2.set_ylim(0, 220)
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
    ap.add_argument("--seed", type=int, default=None, help="one specimen (default 1)")
    ap.add_argument("--seeds", type=int, nargs="*", default=None, help="several specimens")
    ap.add_argument("--grains", type=int, default=1000)
    ap.add_argument("--out", default=os.path.join(here, "out"))
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="extra LAMMPS variable for in.asan_ucs (repeatable)")
    ap.add_argument("--reference", default=None,
                    help="ucs_results.json of a run without splitting (intact strength per angle)")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--collect", action="store_true",
                    help="do not run: read the logs and CSVs already in --out")
    args = ap.parse_args()
    build = os.path.abspath(args.build)
    OUT = os.path.abspath(args.out)
    os.makedirs(OUT, exist_ok=True)
    seeds = args.seeds or [args.seed or 1]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               LD_LIBRARY_PATH=build)
    jobs = max(1, args.jobs // args.np)
    t0 = time.time()
    if args.collect:
        results = [parse_run(b, s, args.np, None) for s in seeds for b in args.beta]
    else:
        with cf.ThreadPoolExecutor(jobs) as ex:
            futs = [ex.submit(run_one, build, b, s, args.grains, args.np, args.var, env)
                    for s in seeds for b in args.beta]
            results = [f.result() for f in futs]
    total = time.time() - t0
    reference = None
    if args.reference:
        with open(args.reference) as f:
            reference = json.load(f)["results"]
    ref_ucs = mean_by_beta(reference, "UCS") if reference else {}
    C0 = intact_strength(results)
    print(f"{'beta':>5} {'seed':>4} {'E GPa':>8} {'TI GPa':>8} {'err %':>6} {'UCS MPa':>8} "
          f"{'Jaeger':>7} {'err %':>6} {'tension':>7} {'shear':>6} {'splits':>6} "
          f"{'vmax m/s':>8} {'gxz/TI':>6} {'wall s':>7}")
    for r in results:
        err = 100 * (r["E"] / r["E_theory"] - 1)
        uj = ucs_jaeger(r["beta"], C0)
        print(f"{r['beta']:5g} {r['seed']:4d} {r['E'] / 1e9:8.2f} {r['E_theory'] / 1e9:8.2f} "
              f"{err:6.2f} {r['UCS'] / 1e6:8.1f} {uj / 1e6:7.1f} {100 * (r['UCS'] / uj - 1):6.1f} "
              f"{r['broken_tension']:7d} {r['broken_shear']:6d} "
              f"{r['split_tension'] + r['split_shear']:6d} {r['vmax']:8.2f} "
              f"{r['gamma_ratio']:6.3f} {r['wall_s']:7.1f}")
    if len(seeds) > 1 or reference:
        Um, Em = mean_by_beta(results, "UCS"), mean_by_beta(results, "E")
        print(f"mean of seeds {seeds}:")
        print(f"{'beta':>5} {'E GPa':>8} {'err %':>6} {'UCS MPa':>8} {'Jaeger':>7} {'err %':>6}"
              + (f" {'intact':>7} {'Jaeger/intact':>13} {'err %':>6}" if reference else ""))
        for b in sorted(Um):
            uj = ucs_jaeger(b, C0)
            line = (f"{b:5g} {Em[b] / 1e9:8.2f} {100 * (Em[b] / E_theory(b) - 1):6.2f} "
                    f"{Um[b] / 1e6:8.1f} {uj / 1e6:7.1f} {100 * (Um[b] / uj - 1):6.1f}")
            if b in ref_ucs:
                ui = min(ref_ucs[b], ucs_jaeger(b, 1e30))
                line += f" {ref_ucs[b] / 1e6:7.1f} {ui / 1e6:13.1f} {100 * (Um[b] / ui - 1):6.1f}"
            print(line)
    has_ends = any(r["beta"] in (0, 90) for r in results)
    print(f"Jaeger: plane of weakness (cleavage c = {C_CLEAV / 1e6:.1f} MPa, phi = "
          f"{math.degrees(PHI_CLEAV):g}) with C0 = {C0 / 1e6:.1f} MPa, "
          + ("the mean GBM UCS at beta = 0 and 90" if has_ends else
             "the bonds' Mohr-Coulomb strength (no 0 or 90 degree run in this set)")
          + ("; intact: the model without splitting at the same angle" if reference else ""))
    print(f"total {total:.1f} s on {jobs} job(s) x {args.np} rank(s); output in {OUT}")
    with open(os.path.join(OUT, "ucs_results.json"), "w") as f:
        json.dump(dict(results=results, total_s=total, jobs=jobs, np=args.np, C0=C0,
                       seeds=seeds), f)
    if not args.no_plot:
        plots(results, reference)
    return results


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
