#!/usr/bin/python3
"""Elastic wave speeds of the grain model against the Christoffel solution (examples/waves).

A box periodic in x, y and z (ldem-voronoi --periodic xyz), long along x, carries a plane
pulse of particle velocity polarized along one wave mode of the transversely isotropic
(TI) solid: in.waves gives every grain v = amp p exp(-x^2 / (2 sig^2)), with p the
mode's polarization from the Christoffel equation, and records the mean of v . p over six
gauge slabs.  The speed is the slope of distance against arrival time (the centroid of
the squared gauge signal, in a window that follows the pulse), fitted over the gauges;
the dispersion comes from standing waves (in.modes): every grain starts with
v = amp p sum_m cos(2 pi m x / L), m = 1 ... 12, and the frequency of each Fourier
component, fitted to its projection, gives the phase speed omega / k at the wavelength
L / m.  Propagation is along x; the isotropy-plane normal a lies in the x-z plane at the
angle PHI to x: 0 = across the isotropy plane, 90 = along it, 45 in between.  Modes, for
each PHI: qP, qSV (polarized in the x-z plane) and SH (polarized along y).

  examples/waves/waves.py --build build                  # 3 orientations x 3 modes
  examples/waves/waves.py --build build --phi 45 --np 2
  examples/waves/waves.py --build build --sig 6 --nx 192      # longer waves, longer box

Prints the table of doc/validation.md 6, writes OUT/waves.json, OUT/waves_signals.png
(gauge signals) and OUT/waves_dispersion.png (phase speed / Christoffel speed against
wavelength / grain size).  Functions christoffel, arrival_times, fit_speed,
run_mode and run_modes are used by unittest/python/test_waves.py.
"""
import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

here = pathlib.Path(__file__).resolve().parent

# Asan gneiss (Table 1 of the paper): E1 normal to the isotropy plane, E2 in it
RHO = 2500.0
ASAN = dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3)


def ti_stiffness(E1, E2, G12, nu12, nu23, a):
    """Fourth-order TI stiffness (Pa) about the unit normal a of the isotropy plane."""
    S = np.zeros((6, 6))
    G23 = E2 / (2 * (1 + nu23))
    S[0, 0], S[1, 1], S[2, 2] = 1 / E1, 1 / E2, 1 / E2
    S[0, 1] = S[1, 0] = S[0, 2] = S[2, 0] = -nu12 / E1
    S[1, 2] = S[2, 1] = -nu23 / E2
    S[3, 3], S[4, 4], S[5, 5] = 1 / G23, 1 / G12, 1 / G12
    Cv = np.linalg.inv(S)    # Voigt 11 22 33 23 31 12, material frame (1 = normal)
    idx = [[0, 5, 4], [5, 1, 3], [4, 3, 2]]
    Cm = np.array([[[[Cv[idx[i][j], idx[k][l]] for l in range(3)] for k in range(3)]
                    for j in range(3)] for i in range(3)])
    a = np.asarray(a, float) / np.linalg.norm(a)
    t = np.cross(a, [1, 0, 0] if abs(a[0]) < 0.9 else [0, 1, 0])
    t /= np.linalg.norm(t)
    Q = np.array([a, t, np.cross(a, t)]).T
    return np.einsum("ia,jb,kc,ld,abcd->ijkl", Q, Q, Q, Q, Cm)


def axis_of(phi_deg):
    """Isotropy-plane normal at phi to the propagation direction x, in the x-z plane."""
    p = math.radians(phi_deg)
    return np.array([math.cos(p), 0.0, math.sin(p)])


def christoffel(mat, phi_deg, rho=RHO, n=(1.0, 0.0, 0.0)):
    """Phase speeds (m/s) and polarizations of qP, qSV and SH along n: the eigenvalues
    rho c^2 and eigenvectors of Gamma_ik = C_ijkl n_j n_l.  SH is the mode polarized
    along y (normal to the plane of n and a), qP the fastest of the other two."""
    C = ti_stiffness(**mat, a=axis_of(phi_deg))
    n = np.asarray(n, float)
    G = np.einsum("ijkl,j,l->ik", C, n, n)
    w, V = np.linalg.eigh(G)
    modes = {}
    ish = int(np.argmax(np.abs(V[1, :])))
    rest = [k for k in range(3) if k != ish]
    iqp = max(rest, key=lambda k: w[k])
    iqsv = min(rest, key=lambda k: w[k])
    for name, k in (("qP", iqp), ("qSV", iqsv), ("SH", ish)):
        p = V[:, k] * (1.0 if V[np.argmax(np.abs(V[:, k])), k] > 0 else -1.0)
        modes[name] = (math.sqrt(w[k] / rho), p)
    return modes


def ti_lambda_min(mat):
    """Smallest eigenvalue of C as a map of symmetric strains (Pa)."""
    C = ti_stiffness(**mat, a=(0, 0, 1))
    pairs = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    f = [1, 1, 1, math.sqrt(2), math.sqrt(2), math.sqrt(2)]
    M = np.array([[C[i, j, k, l] * f[a] * f[b] for b, (k, l) in enumerate(pairs)]
                  for a, (i, j) in enumerate(pairs)])
    return float(np.linalg.eigvalsh(M)[0])


# ---------------------------------------------------------------------------------------
# signal analysis

def arrival_times(t, S, xg, c_guess, sig, iters=8):
    """Arrival time of the +x pulse at each gauge: the centroid of s^2 over a window of
    +-4 pulse widths that starts at the predicted time x/c_guess and is moved to the
    centroid until it settles (so the guess does not bias the result)."""
    tw = 4.0 * sig / c_guess
    out = []
    for k, x in enumerate(xg):
        s = S[:, k]
        tc = x / c_guess
        for _ in range(iters):
            m = (t > tc - tw) & (t < tc + tw)
            e = s[m] ** 2
            if e.sum() == 0.0:
                break
            tc = float((t[m] * e).sum() / e.sum())
        out.append(tc)
    return np.array(out)


def fit_speed(xg, ta):
    """Least-squares slope of distance against arrival time, and the largest residual."""
    A = np.vstack([ta, np.ones_like(ta)]).T
    (c, x0), *_ = np.linalg.lstsq(A, xg, rcond=None)
    return float(c), float(np.max(np.abs(A @ [c, x0] - xg)))


# ---------------------------------------------------------------------------------------
# runs

def find_exe(build, name, env):
    return os.environ.get(env) or str((pathlib.Path(build) / name).resolve())


def run_lammps(lmp, script, wd, var, nprocs=1, mpirun="mpirun"):
    """Run the input `script` (a file of this folder) in the folder wd with the variables
    var; returns (log text, time step, wall time).  Raises with the end of the output if
    LAMMPS fails."""
    cmd = [lmp, "-in", str(here / script), "-log", "log.lammps", "-screen", "none"]
    for k, v in var.items():
        cmd += ["-var", k, repr(v) if isinstance(v, float) else str(v)]
    if nprocs > 1:
        cmd = [mpirun, "-np", str(nprocs), "--oversubscribe"] + cmd
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.time()
    res = subprocess.run(cmd, cwd=wd, capture_output=True, text=True, env=env)
    wall = time.time() - t0
    log = (wd / "log.lammps").read_text() if (wd / "log.lammps").exists() else ""
    if res.returncode != 0:
        raise RuntimeError(f"LAMMPS failed ({wd.name}):\n{res.stdout[-1500:]}"
                           f"{res.stderr[-1500:]}{log[-1500:]}")
    # the time step: the log's echo of the timestep command, after substitution
    ts = None
    for line in log.splitlines():
        w = line.split()
        if len(w) == 2 and w[0] == "timestep" and not w[1].startswith("$"):
            ts = float(w[1])
    return log, ts, wall


def material_vars(data, mat, phi, p, E_R, form, d, fdt):
    """The variables in.waves and in.modes share: the specimen, the material, its
    orientation, the polarization, the time step and the ghost cutoff."""
    a = axis_of(phi)
    return dict(data=str(data), E1=mat["E1"], E2=mat["E2"], G12=mat["G12"], nu12=mat["nu12"],
                nu23=mat["nu23"], ER=E_R, form=form, ax=a[0], ay=a[1], az=a[2], px=p[0],
                py=p[1], pz=p[2], fdt=fdt, cut=2.5 * d)


def make_specimen(voronoi, work, d, nx, nyz, seed, lloyd=5):
    """A periodic box of nx x nyz x nyz grain sizes d (metres)."""
    L = (nx * d, nyz * d, nyz * d)
    n = nx * nyz * nyz
    data = pathlib.Path(work) / f"box_{nx}x{nyz}_s{seed}.data"
    if not data.exists():
        subprocess.run([voronoi, "--box", *map(str, L), "--periodic", "xyz", "--grains", str(n),
                        "--seed", str(seed), "--lloyd", str(lloyd), "--density", str(RHO),
                        "--quiet", "-o", str(data)], check=True)
    return data, L


def run_mode(lmp, work, data, L, d, mat, phi, mode, E_R, form="symmetric", sig_d=2.5, amp=0.01,
             fdt=0.5, nprocs=1, tag=None, mpirun="mpirun"):
    """One pulse; returns a dict with the gauge positions, arrival times, fitted speed,
    Christoffel speed, time, signals and the energy record."""
    modes = christoffel(mat, phi)
    c_th, p = modes[mode]
    sig = sig_d * d
    # six gauges from 5 sig ahead of the pulse's start (clear of the initial pulse) to
    # 5 sig short of half the length: the +x pulse passes each before the -x pulse,
    # through the periodic boundary, arrives there (it has L - x to go)
    x1, x6 = 5.0 * sig, 0.5 * L[0] - 5.0 * sig
    if x6 - x1 < 10.0 * d:
        raise ValueError(f"the box ({L[0] / d:.0f} grain sizes long) is too short for a pulse "
                         f"of {sig / d:g} grain sizes: give --nx of at least "
                         f"{(20.0 * sig + 20.0 * d) / d:.0f}")
    xg = np.linspace(x1, x6, 6)
    tend = (xg[-1] + 5.0 * sig) / c_th
    tag = tag or f"phi{phi:g}_{mode}"
    wd = pathlib.Path(work) / tag
    wd.mkdir(parents=True, exist_ok=True)
    var = material_vars(data, mat, phi, p, E_R, form, d, fdt)
    var.update(amp=amp, sig=sig, gw=0.75 * d, tend=tend,
               **{f"g{k + 1}": x for k, x in enumerate(xg)})
    log, ts, wall = run_lammps(lmp, "in.waves", wd, var, nprocs, mpirun)
    G = np.loadtxt(wd / "gauges.txt")
    step = G[:, 0]
    t = step * ts
    S = G[:, 1:7]
    ta = arrival_times(t, S, xg, c_th, sig)
    c_fit, resid = fit_speed(xg, ta)
    energy = []
    for line in log.splitlines():
        w = line.split()
        if len(w) == 7 and w[0].isdigit():
            try:
                energy.append([float(v) for v in w])
            except ValueError:
                pass
    energy = np.array(energy)
    return dict(phi=phi, mode=mode, c=c_fit, c_th=c_th, err=c_fit / c_th - 1.0, resid=resid,
                p=p.tolist(), xg=xg, ta=ta, t=t, S=S, sig=sig, d=d, dt=ts, wall=wall,
                steps=int(step[-1]), energy=energy, form=form, E_R=E_R, nprocs=nprocs)


def fit_frequency(t, a, w0, lo=0.6, hi=1.2):
    """Angular frequency of a(t) = A cos(w t) + B sin(w t): the w in [lo, hi] w0 with the
    smallest least-squares residual (a grid, then golden-section refinement)."""
    def resid(w):
        M = np.vstack([np.cos(w * t), np.sin(w * t)]).T
        c, *_ = np.linalg.lstsq(M, a, rcond=None)
        return float(np.sum((M @ c - a) ** 2))
    ws = np.linspace(lo * w0, hi * w0, 601)
    r = [resid(w) for w in ws]
    k = int(np.argmin(r))
    x0, x1 = ws[max(k - 1, 0)], ws[min(k + 1, len(ws) - 1)]
    g = (np.sqrt(5) - 1) / 2
    for _ in range(60):
        xa, xb = x1 - g * (x1 - x0), x0 + g * (x1 - x0)
        if resid(xa) < resid(xb):
            x1 = xb
        else:
            x0 = xa
    w = 0.5 * (x0 + x1)
    return w, np.sqrt(resid(w) / max(np.sum(a ** 2), 1e-300))


def run_modes(lmp, work, data, L, d, mat, phi, mode, E_R, form="symmetric", amp=1e-3, fdt=0.5,
              nprocs=1, periods=1.25, tag=None, mpirun="mpirun"):
    """Standing waves k_m = 2 pi m / L (m = 1 ... 12) of one mode at once (in.modes); for
    each m the fitted frequency, the phase speed omega / k and the relative fit residual."""
    modes = christoffel(mat, phi)
    c_th, p = modes[mode]
    tag = tag or f"modes_phi{phi:g}_{mode}"
    wd = pathlib.Path(work) / tag
    wd.mkdir(parents=True, exist_ok=True)
    var = material_vars(data, mat, phi, p, E_R, form, d, fdt)
    var.update(amp=amp, lx=L[0], tend=periods * L[0] / c_th, nevery=2)
    log, ts, wall = run_lammps(lmp, "in.modes", wd, var, nprocs, mpirun)
    M = np.loadtxt(wd / "modes.txt")
    t = (M[:, 0] - M[0, 0]) * ts
    out = []
    for m in range(1, 13):
        k = 2 * np.pi * m / L[0]
        w, res_m = fit_frequency(t, M[:, m], c_th * k)
        out.append(dict(m=m, lam_d=L[0] / m / d, c=w / k, ratio=w / k / c_th, resid=res_m))
    return dict(phi=phi, mode=mode, c_th=c_th, modes=out, wall=wall, steps=int(M[-1, 0]))


def energy_change(r):
    """Largest |E_total - E_total(0)| / E_total(0) over the run."""
    e = r["energy"]
    if len(e) < 2:
        return float("nan")
    return float(np.max(np.abs(e[:, 6] - e[0, 6])) / e[0, 6])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default=None, help="output folder (default BUILD/waves)")
    ap.add_argument("--phi", type=float, nargs="+", default=[0.0, 45.0, 90.0],
                    help="angle of the isotropy-plane normal to the propagation direction (deg)")
    ap.add_argument("--modes", nargs="+", default=["qP", "qSV", "SH"])
    ap.add_argument("--d", type=float, default=1e-3, help="grain size (m)")
    ap.add_argument("--nx", type=int, default=128, help="length of the box in grain sizes")
    ap.add_argument("--nyz", type=int, default=8, help="width of the box in grain sizes")
    ap.add_argument("--sig", type=float, nargs="+", default=[2.5, 4.0],
                    help="pulse widths in grain sizes (each a set of runs)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--form", default="symmetric")
    ap.add_argument("--er", type=float, default=None, help="E_R (GPa; default lambda_min(C))")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--no-dispersion", action="store_true", help="pulses only (no in.modes runs)")
    a = ap.parse_args()
    out = pathlib.Path(a.out or pathlib.Path(a.build) / "waves").resolve()
    out.mkdir(parents=True, exist_ok=True)
    lmp = find_exe(a.build, "lmp", "LDEM_LMP")
    vor = find_exe(a.build, "ldem-voronoi", "LDEM_VORONOI")
    mat = ASAN
    E_R = a.er * 1e9 if a.er else ti_lambda_min(mat)
    data, L = make_specimen(vor, out, a.d, a.nx, a.nyz, a.seed)
    ngr = a.nx * a.nyz * a.nyz
    print(f"{ngr} grains ({a.nx} x {a.nyz} x {a.nyz} grain sizes, periodic), d = {a.d * 1e3:g} mm, "
          f"pulse sigma = {', '.join(f'{v:g}' for v in a.sig)} d, E_R = {E_R / 1e9:.4g} GPa, force {a.form}, {a.np} rank(s)")
    print("| pulse sigma (d) | angle of a to x | mode | Christoffel (m/s) | LDEM (m/s) | error | "
          "fit residual (d) | energy change | steps | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    results = []
    for sig in a.sig:
        for phi in a.phi:
            for mode in a.modes:
                r = run_mode(lmp, out, data, L, a.d, mat, phi, mode, E_R, a.form, sig,
                             nprocs=a.np, tag=f"sig{sig:g}_phi{phi:g}_{mode}")
                r["grains"] = ngr
                results.append(r)
                print(f"| {sig:g} | {phi:g} | {mode} | {r['c_th']:.1f} | {r['c']:.1f} | "
                      f"{100 * r['err']:+.2f} % | {r['resid'] / a.d:.3f} | "
                      f"{energy_change(r):.1e} | {r['steps']} | {r['wall']:.1f} |", flush=True)
    # dispersion: standing waves of 12 wavelengths L/m at once (in.modes), per mode
    disp = []
    if not a.no_dispersion:
        print("\nphase speed / Christoffel speed of standing waves, wavelength L/m (in.modes):")
        print("| angle of a to x | mode | " + " | ".join(f"{a.nx / m:.1f} d" for m in range(1, 13))
              + " | wall (s) |")
        print("|---|---|" + "---|" * 13)
        for phi in a.phi:
            for mode in a.modes:
                r = run_modes(lmp, out, data, L, a.d, mat, phi, mode, E_R, a.form, nprocs=a.np)
                disp.append(r)
                print(f"| {phi:g} | {mode} | " + " | ".join(f"{q['ratio']:.4f}" for q in r["modes"])
                      + f" | {r['wall']:.0f} |", flush=True)
    js = [dict((k, v) for k, v in r.items() if k not in ("t", "S", "energy", "xg", "ta"))
          | dict(xg=r["xg"].tolist(), ta=r["ta"].tolist(), energy_change=energy_change(r))
          for r in results]
    (out / "waves.json").write_text(json.dumps(dict(results=js, dispersion=disp), indent=1))
    if not a.no_plot:
        plot(results, disp, out, a.d)
    print(f"wrote {out / 'waves.json'}")


def plot(results, disp, out, d):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    phis = sorted({r["phi"] for r in results})
    modes = ["qP", "qSV", "SH"]
    results = [r for r in results if r["sig"] == results[0]["sig"]]    # signals: first width
    fig, axs = plt.subplots(len(phis), 3, figsize=(12, 2.6 * len(phis)), squeeze=False)
    for r in results:
        ax = axs[phis.index(r["phi"])][modes.index(r["mode"])]
        for k in range(r["S"].shape[1]):
            ax.plot(r["t"] * 1e6, r["S"][:, k] / 0.01, lw=0.8)
            ax.axvline(r["xg"][k] / r["c_th"] * 1e6, color="0.6", lw=0.5, ls=":")
        ax.set_title(f"a at {r['phi']:g} deg to x, {r['mode']}: {r['c']:.0f} m/s "
                     f"({100 * r['err']:+.1f} %)", fontsize=9)
        ax.set_xlabel("time (us)", fontsize=8)
    fig.suptitle(f"gauge signals (v . p / amp), pulse sigma = {results[0]['sig'] / d:g} grain "
                 "sizes; dotted: Christoffel arrival at each gauge", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "waves_signals.png", dpi=110)
    if not disp:
        return
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for r in disp:
        lam = [q["lam_d"] for q in r["modes"]]
        ax.plot(lam, [q["ratio"] for q in r["modes"]], "o-", ms=3, lw=1,
                label=f"{r['phi']:g} deg {r['mode']}")
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_xscale("log")
    ax.set_xlabel("wavelength / grain size")
    ax.set_ylabel("phase speed / Christoffel speed")
    ax.set_title("standing plane waves in a periodic block (in.modes)", fontsize=9)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(out / "waves_dispersion.png", dpi=110)


if __name__ == "__main__":
    sys.exit(main())
