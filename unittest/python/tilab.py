"""Quasi-static virtual laboratory tests on GBM specimens (used by test_ti_lab.py and the
benchmarks): uniaxial stress between frictionless platens, strain from a gauge fit."""
import re

import numpy as np

from ldemtest import READ_DATA, Grains, run_lammps

HEAD = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff {cut}
special_bonds lj 0 1 1 coul 0 1 1
"""

ASAN = dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3)


def compliance_lab(mat, axis):
    """6x6 lab compliance (Voigt xx yy zz yz xz xy, engineering shear) about normal axis."""
    from test_fictitious import ti_stiffness
    C = ti_stiffness(**mat, a=axis)
    pairs = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    Cv = np.array([[C[i, j, k, l] for (k, l) in pairs] for (i, j) in pairs])
    return np.linalg.inv(Cv)


def uniaxial(workdir, data, mat, axis, E_R, load=2, strain=-1e-4, steps=6000, nprocs=1,
             force="average", gauge=0.25, tag="u", shear=None, stress_out=None):
    """Uniaxial stress along box axis `load` (0, 1, 2) between frictionless platens (the
    end layers of grains, 6 % of the length each, move only along the load), or with
    shear = k a simple shear: the end layers are held in all three directions and one of
    them moves along axis k.  Returns the platen stress (Pa), the gauge strain tensor eps
    (3x3; least-squares fit of the displacements of the grains within +-gauge*L of the
    centre along the load axis) and the LAMMPS loop time (s).  Relaxation: damped
    (Cundall 0.7) loading over half the steps, then holding; 6000 steps converge the
    gauge strain to 1e-10 on 2000 grains."""
    grains = Grains(data)
    c = grains.x[:, load]
    L = c.max() - c.min()
    span = [np.ptp(grains.header[k]) / 1.1 for k in ("xlo", "ylo", "zlo")]
    area = np.prod([span[k] for k in range(3) if k != load])
    lo, hi = c.min() + 0.06 * L, c.max() - 0.06 * L
    dim = "xyz"[load]
    bounds = {d: "INF INF" for d in "xyz"}
    nulls = ["NULL", "NULL", "NULL"]
    nulls[load] = "0.0"
    vel = ["NULL", "NULL", "NULL"]
    vel[load] = "v_vp"
    zero = ["NULL", "NULL", "NULL"]
    zero[load] = "0"
    comp = load
    if shear is not None:
        nulls = ["0.0", "0.0", "0.0"]
        zero = ["0", "0", "0"]
        vel = ["0", "0", "0"]
        vel[shear] = "v_vp"
        comp = shear

    def region(name, a, b):
        bb = dict(bounds)
        bb[dim] = f"{a} {b}"
        return f"region {name} block {bb['x']} {bb['y']} {bb['z']} units box\n"

    fs = "" if mat is None else (
        f"fix fs all fictitious-stress {mat['E1']} {mat['E2']} {mat['G12']} {mat['nu12']} "
        f"{mat['nu23']} axis {axis[0]} {axis[1]} {axis[2]} force {force}\n")
    script = HEAD.format(cut=0.4 * L) + READ_DATA.format(file=str(data)) + f"""
bond_style rbsn/aniso
bond_coeff * {E_R}
{fs}{region('rlo', 'INF', lo)}{region('rhi', hi, 'INF')}group lo region rlo
group hi region rhi
compute dt all grain/timestep
compute gs all grain-stress
run 0 post no
variable dt equal 0.4*c_dt
timestep ${{dt}}
variable vp equal {strain}*{L}/({steps}*0.5*dt)
velocity hi set {' '.join(vel)} units box
velocity lo set {' '.join(zero)} units box
fix 1 all nve/grain
fix fhi hi setforce {' '.join(nulls)}
fix flo lo setforce {' '.join(nulls)}
fix damp all damping/cundall 0.7 0.7
thermo 0
run {steps // 2} post no
velocity hi set {' '.join(zero)} units box
run {steps // 2} post no
variable fr equal f_fhi[{comp + 1}]
print "REACTION $(v_fr:%.17g)"
write_dump all custom {tag}.dump id x y z c_gs[1] c_gs[2] c_gs[3] c_gs[4] c_gs[5] c_gs[6] modify sort id format float %.17g
"""
    res = run_lammps(script, workdir, nprocs=nprocs, timeout=1800, name=f"in.{tag}")
    assert res.returncode == 0, res.output[-3000:]
    fr = float(re.search(r"^REACTION (\S+)", res.stdout, re.M).group(1))
    wall = float(re.findall(r"Loop time of (\S+)", res.stdout)[-1]) + \
        float(re.findall(r"Loop time of (\S+)", res.stdout)[-2])
    rows = np.loadtxt(workdir / f"{tag}.dump", skiprows=9)
    xnew = {int(r[0]): r[1:4] for r in rows}
    sgs = {int(r[0]): r[4:10] for r in rows}
    sel = [k for k in range(len(grains.ids)) if abs(c[k] - c.mean()) < gauge * L]
    # volume-weighted Love-Weber stress of the gauge grains (xx yy zz xy xz yz)
    vol = np.array([grains.volume[k] for k in sel])
    sg = np.sum([grains.volume[k] * sgs[grains.ids[k]] for k in sel], axis=0) / vol.sum()
    gauge_stress = np.array([[sg[0], sg[3], sg[4]], [sg[3], sg[1], sg[5]], [sg[4], sg[5], sg[2]]])
    X = np.array([grains.x[k] for k in sel])
    U = np.array([xnew[grains.ids[k]] - grains.x[k] for k in sel])
    coef = np.linalg.lstsq(np.hstack([X, np.ones((len(sel), 1))]), U, rcond=None)[0]
    G = coef[:3].T
    eps = 0.5 * (G + G.T)
    if stress_out is not None:
        stress_out[:] = gauge_stress
    return -fr / area, eps, wall


def voigt(eps):
    return np.array([eps[0, 0], eps[1, 1], eps[2, 2], 2 * eps[1, 2], 2 * eps[0, 2], 2 * eps[0, 1]])


def fit_constants(columns, axis, guess):
    """TI constants whose lab compliance best matches measured compliance columns
    {load index: strain vector per unit stress}."""
    from scipy.optimize import least_squares
    keys = ("E1", "E2", "G12", "nu12", "nu23")

    def resid(p):
        mat = dict(E1=p[0] * 1e9, E2=p[1] * 1e9, G12=p[2] * 1e9, nu12=p[3], nu23=p[4])
        S = compliance_lab(mat, axis)
        out = []
        for k, col in columns.items():
            out.extend((S[:, k] - col) / abs(S[k, k]))
        return out

    p0 = [guess["E1"] / 1e9, guess["E2"] / 1e9, guess["G12"] / 1e9, guess["nu12"], guess["nu23"]]
    sol = least_squares(resid, p0)
    p = sol.x
    return dict(E1=p[0] * 1e9, E2=p[1] * 1e9, G12=p[2] * 1e9, nu12=p[3], nu23=p[4])
