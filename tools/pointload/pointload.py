#!/usr/bin/python3
"""Point load on a transversely isotropic cube: the GBM (LDEM) against a finite element
solution (CalculiX), after the paper's section 3.1.

Problem (SI units): cube of side L = 0.1 m centred at the origin; bottom face z = -L/2
clamped (FEM: its nodes fixed; GBM: the grains touching it held fixed); a vertical point
load P = 1 kN downward at the centre of the top face, on the axis; all other faces free.
The GBM applies P at that point of the grain that holds it (fix point/load: the force and
its torque about the grain's centroid); the FEM applies it to the node at the centre of
the top face (--fem-load point, the default).  The earlier, eccentric variant (--load
centroid) applies P at the loaded grain's centroid, up to half a grain off the axis; the
FEM then makes its nodes inside that grain one rigid body loaded at the centroid
(--fem-load rigid) or spreads P over the grain's top face (--fem-load patch).  Material: E1 = 30, E2 = 70, G12 = 20 GPa, nu12 = 0.2,
nu23 = 0.3 (index 1 = normal of the isotropy plane), E_RBSN = E1.  The isotropy plane makes
the angle theta with the vertical: normal a = (cos theta, 0, sin theta), so theta = 0 is a
vertical plane and theta = 90 a horizontal one; the vertical mid-plane y = 0 contains the
load and the normal.  Compared: the minimum principal stress sigma_3 (compression
negative) at the GBM grain centroids within half a grain size of the mid-plane, against
the FEM stress interpolated there, excluding 2 grain sizes around the load and 1 at the
faces: relative L2 error.

    pointload.py all --build build --out build/pointload --figures doc/figures
                                                  # 3 orientations x 3 resolutions
    pointload.py one --build build --grains 10000 --theta 60 --out DIR
    pointload.py rigid-grain --build build --theta 60 --seeds 1 2 3 --out DIR
                                                  # what the rigid loaded grain alone does
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLE = os.path.join(HERE, "..", "..", "examples", "point_load")
sys.path.insert(0, os.path.join(HERE, "..", "..", "unittest", "python"))

L = 0.1
P = 1.0e3
MAT = dict(E1=30e9, E2=70e9, G12=20e9, nu12=0.2, nu23=0.3)
# graded specimens of the study: (grains, ldem-voronoi --grade arguments)
# fine grains within 15 mm of the load, growing by 1.2 per grain outwards to 3x that size
GRADE = ("0", "0", str(L / 2), "0.015", "3", "1.2")
GRADED = [(1500, GRADE), (3000, GRADE)]
# --pin: a nucleus on the axis this fraction of the mean grain size below the loaded point
# (0.5: a whole grain centred under the load; doc/validation.md 3)
PIN = 0.5
# --load pad: the load as a uniform pressure on a disc of this radius about the top centre
# (a loading pad of 10 mm; fix point/load radius in the GBM, the consistent nodal loads of
# the same pressure in the FEM; doc/validation.md 3)
PAD = 0.005
PAD_POINTS_FEM = 20000      # quadrature points of the pad in the FEM (the GBM: 256)


def env_for(build):
    return dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                LD_LIBRARY_PATH=build)


# ----------------------------------------------------------------------------- GBM

def run_gbm(build, work, grains, theta, seed=1, nprocs=2, extra=(), load="point", grade=None,
            lloyd=None, pin=None, radius=PAD):
    from ldemtest import Grains
    env = env_for(build)
    os.makedirs(work, exist_ok=True)
    data = os.path.join(work, "pl.data")
    t0 = time.time()
    gen = [f"{build}/ldem-voronoi", "--box", str(L), str(L), str(L), "--grains", str(grains),
           "--seed", str(seed), "--quiet", "-o", data]
    if grade:
        gen += ["--grade"] + [str(v) for v in grade]
    if lloyd is not None:
        gen += ["--lloyd", str(lloyd)]
    if pin is not None:
        # a nucleus on the axis, pin x the mean grain size below the loaded point: the
        # loaded grain is centred on the load
        if grade:
            raise SystemExit("--pin is measured on uniform specimens only")
        d = (L ** 3 / grains) ** (1 / 3)
        gen += ["--pin", "0", "0", repr(L / 2 - pin * d)]
    subprocess.run(gen, check=True, env=env)
    g = Grains(data)
    bottom = [int(g.ids[k]) for k in range(len(g.ids)) if any(t == -5 for t, _, _ in g.faces[k])]
    # the grain whose top face contains the top centre
    gload = None
    for k in range(len(g.ids)):
        for fi, (t, _, vs) in enumerate(g.faces[k]):
            if t != -6:
                continue
            poly = np.array([g.verts[k][v][:2] for v in vs])
            # point-in-convex-polygon by signs of cross products (ccw seen from +z)
            ok = True
            for a, b in zip(poly, np.roll(poly, -1, axis=0)):
                if (b[0] - a[0]) * (0 - a[1]) - (b[1] - a[1]) * (0 - a[0]) < 0:
                    ok = False
                    break
            if ok:
                gload = int(g.ids[k])
    assert gload is not None
    kload = g.index[gload]
    patch = [np.array([g.verts[kload][v][:2] for v in vs]) for t, _, vs in g.faces[kload] if t == -6][0]
    with open(os.path.join(work, "groups.in"), "w") as f:
        for i in range(0, len(bottom), 500):
            f.write("group bottom id " + " ".join(map(str, bottom[i:i + 500])) + "\n")
        f.write(f"group loaded id {gload}\n")
    size = (L ** 3 / grains) ** (1 / 3)         # mean grain size
    # the ghost cutoff follows the largest grains (graded specimens)
    cut = size if not grade else float(np.cbrt(g.volume.max()))
    # the relaxation takes a number of wave transits of the cube; its steps follow the
    # time step, set by the grains at the load on a graded specimen
    near = size
    if grade:
        r0 = np.linalg.norm(g.x - np.array([0.0, 0.0, L / 2]), axis=1)
        near = float(np.median(np.cbrt(g.volume[np.argsort(r0)[:20]])))
    nsteps = int(15 * L / near) * 40
    cmd = [f"{build}/lmp", "-in", os.path.join(EXAMPLE, "in.point_load"), "-log", "log.lammps",
           "-var", "data", "pl.data", "-var", "groups", "groups.in", "-var", "theta", str(theta),
           "-var", "size", str(cut), "-var", "nsteps", str(nsteps),
           "-var", "P", str(P), "-var", "L", str(L), "-var", "load", load,
           "-var", "radius", repr(radius)]
    for k, v in MAT.items():
        cmd += ["-var", k, str(v)]
    for k, v in extra:
        cmd += ["-var", k, v]
    if nprocs > 1:
        cmd = ["mpirun", "-np", str(nprocs), "--oversubscribe"] + cmd
    t1 = time.time()
    res = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=env)
    if res.returncode:
        raise SystemExit(res.stdout[-3000:] + res.stderr[-3000:])
    t2 = time.time()
    rows = np.loadtxt(os.path.join(work, "gbm.dump"), skiprows=9)
    # convergence: the loaded grain's height over the last two thermo outputs of the
    # relaxation, relative to its total settlement
    text = res.stdout.split("v_uz")[-1]
    uz = [float(l.split()[2]) for l in text.split("\n") if re.match(r"^\s+\d+\s+\S+\s+\S+\s*$", l)]
    # the loaded grain as a rigid body for --fem-load rigid, loaded where the GBM loads it
    where = g.x[kload] if load == "centroid" else np.array([0.0, 0.0, L / 2])
    rigid = (np.array(list(g.verts[kload].values())), where)
    return dict(rows=rows, size=size, gbm_time=t2 - t1, gen_time=t1 - t0, patch=patch, load=load,
                radius=radius,
                rigid=rigid, grains=g,
                converged=abs(uz[-1] - uz[-2]) / max(abs(uz[-1] - uz[0]), 1e-300))


# ----------------------------------------------------------------------------- FEM

def graded(n, lo, hi, focus, ratio):
    """n intervals on [lo, hi], geometric towards `focus` (lo or hi); ratio = largest/smallest."""
    q = ratio ** (1.0 / max(n - 1, 1))
    w = q ** np.arange(n)
    w /= w.sum()
    x = lo + (hi - lo) * np.concatenate([[0], np.cumsum(w)])
    if focus == lo:
        return x
    return (lo + hi - x)[::-1]


def inside(poly, p):
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) < 0:
            return False
    return True


def pad_points(R, n):
    """n points of equal weight 1/n covering the disc of radius R about the origin evenly
    (a Vogel sunflower: the k-th point at radius R sqrt((k + 1/2)/n), turned by the golden
    angle): the quadrature of a uniform pressure on a circular pad."""
    k = np.arange(n)
    r = R * np.sqrt((k + 0.5) / n)
    phi = k * np.pi * (3.0 - np.sqrt(5.0))
    xy = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    xy -= xy.mean(axis=0)       # centred: the resultant acts on the centre (as fix point/load)
    return np.column_stack([xy, np.full(n, 1.0 / n)])


def run_fem(work, theta, n=40, patch=None, rigid=None, pad=None):
    """C3D8I (incompatible modes) on a rectilinear mesh graded towards the load point.
    patch: polygon (x, y) of the loaded grain's top face; the load is then spread over the
    top nodes inside it in proportion to their tributary areas (uniform pressure); None: a
    single node. rigid: (vertices, centroid) of the loaded grain; the FEM nodes inside that
    polyhedron then move as one rigid body (CalculiX *RIGID BODY) and carry the load at the
    point where the GBM applies it (the top centre, or the centroid with --load centroid),
    as the rigid GBM grain does (overrides patch)."""
    os.makedirs(work, exist_ok=True)
    half = n // 2
    xs = np.concatenate([graded(half, -L / 2, 0.0, 0.0, 8.0)[:-1], graded(half, 0.0, L / 2, 0.0, 8.0)])
    zs = graded(n, -L / 2, L / 2, L / 2, 8.0)
    nx, nz = len(xs), len(zs)
    nid = lambda i, j, k: 1 + i + nx * (j + nx * k)
    th = np.radians(theta)
    a = np.array([np.cos(th), 0.0, np.sin(th)])
    b = np.array([0.0, 1.0, 0.0])
    G23 = MAT["E2"] / (2 * (1 + MAT["nu23"]))
    lines = ["*HEADING", f"LDEM point load, theta = {theta}", "*NODE, NSET=NALL"]
    for k in range(nz):
        for j in range(nx):
            for i in range(nx):
                lines.append(f"{nid(i, j, k)}, {xs[i]:.12g}, {xs[j]:.12g}, {zs[k]:.12g}")
    lines.append("*ELEMENT, TYPE=C3D8I, ELSET=EALL")
    e = 1
    for k in range(nz - 1):
        for j in range(nx - 1):
            for i in range(nx - 1):
                c = [nid(i, j, k), nid(i + 1, j, k), nid(i + 1, j + 1, k), nid(i, j + 1, k),
                     nid(i, j, k + 1), nid(i + 1, j, k + 1), nid(i + 1, j + 1, k + 1),
                     nid(i, j + 1, k + 1)]
                lines.append(f"{e}, " + ", ".join(map(str, c)))
                e += 1
    lines += ["*NSET, NSET=NBOT"] + [str(nid(i, j, 0)) for j in range(nx) for i in range(nx)]
    lines += ["*MATERIAL, NAME=TI", "*ELASTIC, TYPE=ENGINEERING CONSTANTS",
              f"{MAT['E1']:.6g}, {MAT['E2']:.6g}, {MAT['E2']:.6g}, {MAT['nu12']}, {MAT['nu12']}, "
              f"{MAT['nu23']}, {MAT['G12']:.6g}, {MAT['G12']:.6g},",
              f"{G23:.6g}",
              # local axis 1 = the normal a, axis 2 = y (in the isotropy plane)
              "*ORIENTATION, NAME=OR1, SYSTEM=RECTANGULAR",
              f"{a[0]:.12g}, {a[1]:.12g}, {a[2]:.12g}, {b[0]}, {b[1]}, {b[2]}",
              "*SOLID SECTION, ELSET=EALL, MATERIAL=TI, ORIENTATION=OR1",
              "*STEP", "*STATIC", "*BOUNDARY", "NBOT, 1, 3", "*CLOAD"]
    if rigid is not None:
        from scipy.spatial import Delaunay
        V, cen = rigid
        tri = Delaunay(V)
        XX, YY, ZZ = np.meshgrid(xs, xs, zs, indexing="ij")
        pts = np.column_stack([XX.ravel(), YY.ravel(), ZZ.ravel()])
        ins = tri.find_simplex(pts, tol=1e-12 * L) >= 0
        ijk = np.argwhere(ins.reshape(nx, nx, nz))
        assert len(ijk) >= 8, "the FEM mesh is too coarse for the loaded grain"
        ref, rot = nx * nx * nz + 1, nx * nx * nz + 2
        # the rigid-body nodes go before *STEP; the load goes on the reference node
        k = lines.index("*MATERIAL, NAME=TI")
        lines[k:k] = (["*NODE", f"{ref}, {cen[0]:.12g}, {cen[1]:.12g}, {cen[2]:.12g}",
                       f"{rot}, {cen[0]:.12g}, {cen[1]:.12g}, {cen[2]:.12g}", "*NSET, NSET=NRIGID"] +
                      [str(nid(i, j, kk)) for i, j, kk in ijk] +
                      [f"*RIGID BODY, NSET=NRIGID, REF NODE={ref}, ROT NODE={rot}"])
        lines.append(f"{ref}, 3, {-P}")
    elif pad is not None:
        # a uniform pressure on a disc: its quadrature points (x, y, weight) as point forces,
        # each shared by the four nodes of the top-face cell that holds it with the face's
        # bilinear shape functions (the consistent nodal loads)
        loads = {}
        for px, py, w in pad:
            i = int(np.clip(np.searchsorted(xs, px) - 1, 0, nx - 2))
            j = int(np.clip(np.searchsorted(xs, py) - 1, 0, nx - 2))
            s_ = (px - xs[i]) / (xs[i + 1] - xs[i])
            t_ = (py - xs[j]) / (xs[j + 1] - xs[j])
            for di, dj, N in ((0, 0, (1 - s_) * (1 - t_)), (1, 0, s_ * (1 - t_)),
                              (0, 1, (1 - s_) * t_), (1, 1, s_ * t_)):
                key = nid(i + di, j + dj, nz - 1)
                loads[key] = loads.get(key, 0.0) + P * w * N
        lines += [f"{k}, 3, {-f:.12g}" for k, f in loads.items()]
    elif patch is None:
        lines.append(f"{nid(half, half, nz - 1)}, 3, {-P}")
    else:
        trib = np.zeros(nx)
        trib[1:] += 0.5 * np.diff(xs)
        trib[:-1] += 0.5 * np.diff(xs)
        loads = {}
        for j in range(nx):
            for i in range(nx):
                if inside(patch, (xs[i], xs[j])):
                    loads[nid(i, j, nz - 1)] = trib[i] * trib[j]
        tot = sum(loads.values())
        assert len(loads) >= 4, "the FEM mesh is too coarse for the load patch"
        lines += [f"{k}, 3, {-P * w / tot:.12g}" for k, w in loads.items()]
    lines += ["*NODE FILE", "U", "*EL FILE", "S", "*END STEP"]
    with open(os.path.join(work, "pl.inp"), "w") as f:
        f.write("\n".join(lines) + "\n")
    t0 = time.time()
    ccx = shutil.which("ccx") or shutil.which("ccx2.20") or "ccx"
    res = subprocess.run([ccx, "-i", "pl"], cwd=work, capture_output=True, text=True,
                         env=dict(os.environ, OMP_NUM_THREADS="2"))
    if res.returncode or not os.path.exists(os.path.join(work, "pl.frd")):
        raise SystemExit("CalculiX failed:\n" + res.stdout[-3000:] + res.stderr[-2000:])
    t1 = time.time()
    # nodal stresses (extrapolated and averaged by CalculiX) from the frd file
    stress = np.zeros((nx * nx * nz, 6))
    with open(os.path.join(work, "pl.frd")) as f:
        inblock = False
        for line in f:
            if line.startswith(" -4  STRESS"):
                inblock = True
                continue
            if inblock:
                if line.startswith(" -3"):
                    break
                if line.startswith(" -1"):
                    node = int(line[3:13])
                    vals = [float(line[13 + 12 * q:25 + 12 * q]) for q in range(6)]
                    stress[node - 1] = vals    # xx yy zz xy yz zx
    grid = stress.reshape(nz, nx, nx, 6).transpose(2, 1, 0, 3)    # [i, j, k]
    return dict(xs=xs, zs=zs, grid=grid, fem_time=t1 - t0, nodes=nx * nx * nz)


def fem_at(fem, pts):
    from scipy.interpolate import RegularGridInterpolator
    out = np.zeros((len(pts), 6))
    for c in range(6):
        f = RegularGridInterpolator((fem["xs"], fem["xs"], fem["zs"]), fem["grid"][..., c])
        out[:, c] = f(pts)
    return out


def fem_grain_average(fem, grains, ids, samples=400, seed=0):
    """FEM stress tensor averaged over each grain's volume (reference geometry, Monte
    Carlo points inside the convex polyhedron): the quantity the GBM's Love-Weber stress
    is, rather than the point value at the centroid."""
    from scipy.spatial import Delaunay
    rng = np.random.default_rng(seed)
    out = np.zeros((len(ids), 6))
    for q, gid in enumerate(ids):
        V = np.array(list(grains.verts[grains.index[int(gid)]].values()))
        lo, hi = V.min(axis=0), V.max(axis=0)
        tri = Delaunay(V)
        pts = np.zeros((0, 3))
        while len(pts) < samples:
            p = lo + (hi - lo) * rng.random((4 * samples, 3))
            pts = np.vstack([pts, p[tri.find_simplex(p) >= 0]])
        pts = np.clip(pts[:samples], [fem["xs"][0], fem["xs"][0], fem["zs"][0]],
                      [fem["xs"][-1], fem["xs"][-1], fem["zs"][-1]])
        out[q] = fem_at(fem, pts).mean(axis=0)
    return out


def sigma3(s):
    """minimum principal stress of rows xx yy zz xy yz zx"""
    out = np.zeros(len(s))
    for k, v in enumerate(s):
        T = np.array([[v[0], v[3], v[5]], [v[3], v[1], v[4]], [v[5], v[4], v[2]]])
        out[k] = np.linalg.eigvalsh(T)[0]
    return out


# ----------------------------------------------------------------------------- compare

def compare(gbm, fem, theta, png=None):
    """Relative L2 errors of the GBM's sigma_3 against the FEM's at the grain centroids
    near the vertical mid-plane: outside 2 grain sizes of the load and 1 of the faces
    ("err"), and over the same points beyond fixed radii of 10 and 20 mm.  On a graded
    specimen the sizes are each grain's own (the cube root of its volume) and the
    exclusion radius is twice the size of the grains at the load."""
    rows, d = gbm["rows"], gbm["size"]
    x, y, z = rows[:, 1], rows[:, 2], rows[:, 3]
    s3_gbm = rows[:, 10]
    g = gbm["grains"]
    if gbm.get("grade"):
        dg = np.array([np.cbrt(g.volume[g.index[int(i)]]) for i in rows[:, 0]])
        r0 = np.sqrt(x ** 2 + y ** 2 + (z - L / 2) ** 2)
        d_load = float(np.median(dg[np.argsort(r0)[:20]]))
    else:
        dg = np.full(len(rows), d)
        d_load = d
    mid = np.abs(y) < 0.5 * dg
    r_load = np.sqrt(x ** 2 + y ** 2 + (z - L / 2) ** 2)
    inner = (r_load > 2 * d_load) & (np.abs(x) < L / 2 - dg) & (z > -L / 2 + dg) & (z < L / 2 - dg)
    sel = mid & inner
    pts = np.column_stack([x[sel], y[sel], z[sel]])
    s3_fem = sigma3(fem_at(fem, pts))

    err = float(np.sqrt(np.sum((s3_gbm[sel] - s3_fem) ** 2) / np.sum(s3_fem ** 2)))

    # fixed physical zones, the same at every resolution: every grain near the mid-plane
    # whose centroid lies beyond R of the load (and 1 grain size inside the faces)
    def beyond(R):
        m = mid & (r_load > R) & (np.abs(x) < L / 2 - dg) & (z > -L / 2 + dg) & (z < L / 2 - dg)
        f = sigma3(fem_at(fem, np.column_stack([x[m], y[m], z[m]])))
        return float(np.sqrt(np.sum((s3_gbm[m] - f) ** 2) / np.sum(f ** 2)))
    err10 = beyond(0.010)
    err_far = beyond(0.020)
    if png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.tri as mtri
        lim = np.percentile(np.abs(s3_fem), 98)
        levels = np.linspace(-lim, 0.2 * lim, 25)
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
        m = mid & (r_load > 0.5 * d)
        tri = mtri.Triangulation(x[m] * 1e3, z[m] * 1e3)
        c0 = ax[0].tricontourf(tri, np.clip(s3_gbm[m], levels[0], levels[-1]), levels, cmap="viridis")
        j0 = np.argmin(np.abs(fem["xs"]))
        XX, ZZ = np.meshgrid(fem["xs"] * 1e3, fem["zs"] * 1e3, indexing="ij")
        s3f = sigma3(fem["grid"][:, j0, :, :].reshape(-1, 6)).reshape(XX.shape)
        ax[1].contourf(XX, ZZ, np.clip(s3f, levels[0], levels[-1]), levels, cmap="viridis")
        tri2 = mtri.Triangulation(x[sel] * 1e3, z[sel] * 1e3)
        dl = np.linspace(-0.3 * lim, 0.3 * lim, 25)
        c2 = ax[2].tricontourf(tri2, np.clip(s3_gbm[sel] - s3_fem, dl[0], dl[-1]), dl, cmap="RdBu_r")
        for a_, t_ in zip(ax, ("GBM (LDEM), grain centroids", "FEM (CalculiX C3D8I)",
                               f"GBM - FEM (compared region), rel. L2 {err:.3f}")):
            a_.set_title(t_)
            a_.set_aspect("equal")
            a_.set_xlabel("x (mm)")
            a_.set_ylabel("z (mm)")
        fig.colorbar(c0, ax=ax[:2], label="sigma_3 (Pa)", shrink=0.8)
        fig.colorbar(c2, ax=ax[2], label="difference (Pa)", shrink=0.8)
        what = ("Point load" if gbm.get("load", "point") != "pad" else
                f"1 kN on a pad of {2e3 * gbm['radius']:g} mm diameter (both models)")
        fig.suptitle(f"{what}, isotropy plane at theta = {theta} deg from vertical, "
                     f"{len(rows)} grains")
        fig.savefig(png, dpi=110)
        plt.close(fig)
    return dict(err=err, err_beyond_10mm=err10, err_beyond_20mm=err_far, points=int(sel.sum()),
                exclusion=2 * d_load)


def plot_error_vs_time(results, png):
    """The user's "error against run time": the relative L2 error of sigma_3 beyond 10 mm
    of the load (left) and outside 2 grain sizes (right) against the GBM wall time;
    uniform and graded specimens, one colour per orientation, seed 1 joined by lines,
    other seeds as dots; the point load against the node FEM (top) and, where the results
    hold them, the load on the 10 mm pad against the pad FEM (bottom)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    loads = ["point"] + (["pad"] if any(r.get("load") == "pad" for r in results) else [])
    fig, axs = plt.subplots(len(loads), 2, figsize=(11.5, 4.4 * len(loads)), squeeze=False)
    colours = {0: "C0", 30: "C3", 60: "C1", 90: "C2"}
    for row, load in enumerate(loads):
        mine = [r for r in results if r.get("load", "point") == load
                and (load != "pad" or r.get("radius", PAD) == PAD)]
        for ax, key, title in ((axs[row][0], "err_beyond_10mm", "beyond 10 mm of the load"),
                               (axs[row][1], "err", "outside 2 grain sizes of the load")):
            for t in sorted({r["theta"] for r in mine}):
                c = colours.get(int(t), "k")
                for graded, style in ((False, "o-"), (True, "s--")):
                    rs = sorted((r for r in mine if r["theta"] == t and
                                 bool(r.get("graded")) == graded and r["seed"] == 1 and
                                 r.get("pin") is None), key=lambda r: r["grains"])
                    if not rs:
                        continue
                    ax.plot([r["gbm_time"] for r in rs], [100 * r[key] for r in rs], style,
                            color=c, label=f"theta = {t:g}, " + ("graded" if graded else "uniform"))
                    for r in rs:
                        ax.annotate(f"{r['grains']}", (r["gbm_time"], 100 * r[key]), fontsize=7,
                                    xytext=(3, 3), textcoords="offset points")
                extra = [r for r in mine if r["theta"] == t and r["seed"] != 1 and r.get("pin") is None]
                ax.plot([r["gbm_time"] for r in extra], [100 * r[key] for r in extra], ".", color=c)
                pinned = [r for r in mine if r["theta"] == t and r.get("pin") is not None]
                if pinned:
                    ax.plot([r["gbm_time"] for r in pinned], [100 * r[key] for r in pinned], "^",
                            color=c, mfc="none",
                            label=f"theta = {t:g}, 1e4 uniform, nucleus under the load")
            ax.axhline(5, color="0.5", ls="--", lw=0.8)
            ax.axhline(10, color="0.5", ls=":", lw=0.8)
            ax.set_xscale("log")
            ax.set_xlabel("GBM wall time, 2 MPI ranks (s)")
            ax.set_ylabel("relative L2 error of sigma_3 (%)")
            ax.set_title(("point load, node FEM: " if load == "point" else
                          f"{2e3 * PAD:g} mm pad, pad FEM: ") + title, fontsize=10)
        axs[row][0].legend(fontsize=7)
    fig.suptitle("1 kN on the axis: GBM against CalculiX loaded the same way (labels: grains; "
                 "dots: seeds 2, 3; triangles: seeds 1-3 with --pin)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def fem_cached(out, theta, n, patch=None, rigid=None, pad=None):
    """The FEM loaded at the centre node (or on a centred pad of radius `pad`) depends only
    on theta and the mesh (and the radius): solved once."""
    work = os.path.join(out, f"fem_t{int(theta)}_n{n}" + ("" if pad is None else f"_pad{pad * 1e3:g}"))
    cache = os.path.join(work, "fem.npz")
    if patch is None and rigid is None and os.path.exists(cache):
        z = np.load(cache)
        return dict(xs=z["xs"], zs=z["zs"], grid=z["grid"], fem_time=float(z["fem_time"]),
                    nodes=int(z["nodes"]))
    fem = run_fem(work, theta, n, patch, rigid,
                  pad=None if pad is None else pad_points(pad, PAD_POINTS_FEM))
    if patch is None and rigid is None:
        np.savez(cache, **fem)
    return fem


def case_tag(t, n, seed, grade=None, load="point", pin=None, radius=PAD):
    """The name of a case's directory and figure."""
    ld = "" if load == "point" else "_" + load + (f"{radius * 1e3:g}" if load == "pad" else "")
    return (f"t{int(t)}_n{n}_s{seed}" + ("_graded" if grade else "") + ld +
            ("" if pin is None else f"_pin{pin:g}"))


def one_case(build, out, n, t, seed, fem_n, load="point", fem_load="point", grade=None,
             extra=(), png=True, lloyd=None, pin=None, radius=PAD):
    tag = case_tag(t, n, seed, grade, load, pin, radius)
    gbm = run_gbm(build, os.path.join(out, "gbm_" + tag), n, t, seed=seed, extra=extra,
                  load=load, grade=grade, lloyd=lloyd, pin=pin, radius=radius)
    gbm["grade"] = grade
    if fem_load == "point":
        fem = fem_cached(out, t, fem_n)
    elif fem_load == "pad":
        fem = fem_cached(out, t, fem_n, pad=radius)
    else:
        fem = run_fem(os.path.join(out, "fem_" + tag), t, fem_n,
                      gbm["patch"] if fem_load == "patch" else None,
                      gbm["rigid"] if fem_load == "rigid" else None)
    r = compare(gbm, fem, t, os.path.join(out, f"pointload_{tag}.png") if png else None)
    r.update(theta=t, grains=n, seed=seed, graded=grade, load=load, fem_load=fem_load,
             fem_n=fem_n, gbm_time=gbm["gbm_time"], fem_time=fem["fem_time"],
             converged=gbm["converged"], vars=list(extra), lloyd=lloyd, pin=pin)
    if load == "pad":
        r["radius"] = radius
    print(json.dumps(r), flush=True)
    return r


def recompute(out, source=None):
    from ldemtest import Grains
    if source:
        old = [json.loads(l) for l in open(source) if l.startswith("{")]
    else:
        old = json.load(open(os.path.join(out, "results.json")))
    res = []
    for r in old:
        grade = r.get("graded")
        tag = case_tag(r["theta"], r["grains"], r["seed"], grade, r.get("load", "point"),
                       r.get("pin"), r.get("radius", PAD))
        work = os.path.join(out, "gbm_" + tag)
        g = Grains(os.path.join(work, "pl.data"))
        gbm = dict(rows=np.loadtxt(os.path.join(work, "gbm.dump"), skiprows=9),
                   size=(L ** 3 / r["grains"]) ** (1 / 3), grains=g, grade=grade)
        fem = fem_cached(out, r["theta"], r["fem_n"],
                         pad=r.get("radius") if r.get("fem_load") == "pad" else None)
        png = os.path.join(out, f"pointload_{tag}.png")
        r.update(compare(gbm, fem, r["theta"], png if os.path.exists(png) else None))
        print(json.dumps(r), flush=True)
        res.append(r)
    return res


def rigid_grain(build, out, n, theta, seed, fem_n):
    """How much of the GBM's error is the rigid loaded grain itself: the FEM with the nodes
    inside that grain made one rigid body loaded at the top centre (as the GBM loads it)
    against the FEM loaded at the centre node, at the GBM's comparison points; and the GBM
    against each of the two FEMs.  Reuses the GBM run of one_case when its dump exists."""
    from ldemtest import Grains
    tag = f"t{int(theta)}_n{n}_s{seed}"
    work = os.path.join(out, "gbm_" + tag)
    if os.path.exists(os.path.join(work, "gbm.dump")):
        g = Grains(os.path.join(work, "pl.data"))
        gid = int(re.search(r"group loaded id (\d+)", open(os.path.join(work, "groups.in")).read()).group(1))
        gbm = dict(rows=np.loadtxt(os.path.join(work, "gbm.dump"), skiprows=9),
                   size=(L ** 3 / n) ** (1 / 3), grains=g,
                   rigid=(np.array(list(g.verts[g.index[gid]].values())), np.array([0.0, 0.0, L / 2])))
    else:
        gbm = run_gbm(build, work, n, theta, seed=seed)
    gbm["grade"] = None
    node = fem_cached(out, theta, fem_n)
    rigid = run_fem(os.path.join(out, "fem_rigid_" + tag), theta, fem_n, rigid=gbm["rigid"])
    # the rigid-grain FEM sampled where the GBM is compared, in the GBM's place
    as_gbm = gbm["rows"].copy()
    pts = np.clip(as_gbm[:, 1:4], -L / 2, L / 2)
    as_gbm[:, 10] = sigma3(fem_at(rigid, pts))
    r = dict(theta=theta, grains=n, seed=seed, fem_n=fem_n,
             gbm_vs_node=compare(gbm, node, theta),
             gbm_vs_rigid=compare(gbm, rigid, theta),
             rigid_vs_node=compare(dict(gbm, rows=as_gbm), node, theta),
             loaded_grain_depth=float(L / 2 - gbm["rigid"][0][:, 2].min()))
    print(json.dumps(r), flush=True)
    return r


def fem_convergence(build, out, theta, seed, meshes=(20, 30, 40), pad=None):
    """The FEM's own mesh convergence: sigma_3 of each mesh at the points of the 1e4-grain
    comparison (theta, seed) against the finest mesh, over the whole compared zone and
    beyond 10 and 20 mm; loaded at the centre node, or on the pad of radius `pad`."""
    dump = os.path.join(out, f"gbm_t{int(theta)}_n10000_s{seed}", "gbm.dump")
    if not os.path.exists(dump):
        run_gbm(build, os.path.dirname(dump), 10000, theta, seed=seed)
    rows, d = np.loadtxt(dump, skiprows=9), (L ** 3 / 10000) ** (1 / 3)
    x, y, z = rows[:, 1], rows[:, 2], rows[:, 3]
    r = np.sqrt(x ** 2 + y ** 2 + (z - L / 2) ** 2)
    keep = (np.abs(y) < 0.5 * d) & (np.abs(x) < L / 2 - d) & (z > -L / 2 + d) & (z < L / 2 - d)
    zones = (("err", keep & (r > 2 * d)), ("err_beyond_10mm", keep & (r > 0.010)),
             ("err_beyond_20mm", keep & (r > 0.020)))
    pts = np.column_stack([x[keep], y[keep], z[keep]])
    fems = {n: fem_cached(out, theta, n, pad=pad) for n in meshes}
    s3 = {n: sigma3(fem_at(fems[n], pts)) for n in meshes}
    ref = s3[meshes[-1]]
    res = []
    for n in meshes[:-1]:
        e = {}
        for name, m in zones:
            m = m[keep]
            e[name] = float(np.sqrt(np.sum((s3[n][m] - ref[m]) ** 2) / np.sum(ref[m] ** 2)))
        e.update(theta=theta, mesh=n, against=meshes[-1], fem_time=fems[n]["fem_time"],
                 load="node" if pad is None else f"pad {pad}")
        print(json.dumps(e), flush=True)
        res.append(e)
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["one", "all", "fem-convergence", "rigid-grain", "plot",
                                     "recompute"],
                    help="one case, the full study, the FEM's own mesh convergence, the share "
                         "of the rigid loaded grain in the error (rigid-grain), or only "
                         "the error-against-time plot of OUT/results.json")
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="pointload_out")
    ap.add_argument("--grains", type=int, default=10000)
    ap.add_argument("--theta", type=float, default=0.0)
    ap.add_argument("--fem-n", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1, help="seed of the Voronoi specimen")
    ap.add_argument("--seeds", type=int, nargs="+", default=None, help="rigid-grain: several seeds")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="extra LAMMPS variable for in.point_load (e.g. E_R, fforce)")
    ap.add_argument("--load", choices=["point", "pad", "centroid"], default="point",
                    help="GBM: the force at the top-centre point (default), as a uniform "
                         "pressure on a pad of --radius about it (fix point/load radius), or "
                         "at the centroid of the grain that holds it (the eccentric variant)")
    ap.add_argument("--radius", type=float, default=PAD,
                    help=f"--load pad: the pad's radius (m, default {PAD})")
    ap.add_argument("--fem-load", choices=["point", "pad", "rigid", "patch"], default=None,
                    help="FEM: the centre node (default with --load point), the same pad "
                         "(default with --load pad), the loaded grain as a rigid body loaded "
                         "at its centroid (default with --load centroid), or uniform pressure "
                         "on that grain's top face")
    ap.add_argument("--grade", nargs="+", default=None,
                    help="graded specimen: the ldem-voronoi --grade arguments")
    ap.add_argument("--lloyd", type=int, default=None,
                    help="one: Lloyd iterations of the specimen (default: ldem-voronoi's, 10)")
    ap.add_argument("--pin", type=float, default=None,
                    help="one: a nucleus on the axis this fraction of a mean grain size below "
                         "the loaded point (ldem-voronoi --pin), so that the loaded grain is "
                         "centred on the load")
    ap.add_argument("--quick", action="store_true", help="all: only seed 1, no 2e4 grains")
    ap.add_argument("--from", dest="source", default=None,
                    help="recompute: the JSON lines printed by a study (default OUT/results.json)")
    ap.add_argument("--figures", default=None,
                    help="copy the PNGs and results.json here (e.g. doc/figures)")
    args = ap.parse_args()
    build = os.path.abspath(args.build)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    fem_load = args.fem_load or {"point": "point", "pad": "pad", "centroid": "rigid"}[args.load]
    resfile = os.path.join(out, "results.json")
    results = []
    if args.mode == "plot":
        with open(resfile) as f:
            results = json.load(f)
    elif args.mode == "recompute":
        # the errors again from the runs' dumps (OUT/results.json or the JSON lines of a log
        # given with --from), e.g. after a change of the error measures
        results = recompute(out, args.source)
        with open(resfile, "w") as f:
            json.dump(results, f, indent=1)
    elif args.mode == "one":
        results = [one_case(build, out, args.grains, args.theta, args.seed, args.fem_n,
                            args.load, fem_load, args.grade, args.var, lloyd=args.lloyd,
                            pin=args.pin, radius=args.radius)]
    elif args.mode == "rigid-grain":
        with open(os.path.join(out, "rigid_grain.json"), "a") as f:
            for seed in args.seeds or [args.seed]:
                r = rigid_grain(build, out, args.grains, args.theta, seed, args.fem_n)
                f.write(json.dumps(r) + "\n")
        return
    elif args.mode == "fem-convergence":
        results = fem_convergence(build, out, args.theta, args.seed,
                                  pad=args.radius if args.load == "pad" else None)
        name = "fem_convergence" + ("_pad" if args.load == "pad" else "") + ".json"
        with open(os.path.join(out, name), "w") as f:
            json.dump(results, f, indent=1)
        return
    else:
        # theta = 60: every uniform resolution and the graded specimens; theta = 0 and 90:
        # 1e4 uniform grains and the graded specimens; 3 seeds at 1e4 uniform grains
        sizes = (2500, 5000, 10000) if args.quick else (2500, 5000, 10000, 20000)
        for t in (60, 0, 90):
            for n in (sizes if t == 60 else (10000,)):
                results.append(one_case(build, out, n, t, 1, args.fem_n, png=(n == 10000)))
            for n, grade in GRADED:
                results.append(one_case(build, out, n, t, 1, args.fem_n, grade=grade,
                                        png=(n == GRADED[-1][0])))
        if not args.quick:
            for t in (60, 0, 90):
                for seed in (2, 3):
                    results.append(one_case(build, out, 10000, t, seed, args.fem_n, png=False))
        # a nucleus on the axis just under the load (ldem-voronoi --pin): 1e4 uniform grains
        for t in (60, 0, 90):
            for seed in ((1,) if args.quick else (1, 2, 3)):
                results.append(one_case(build, out, 10000, t, seed, args.fem_n, pin=PIN,
                                        png=(seed == 1)))
        # the load as a 10 mm pad on both sides (fix point/load radius; the FEM's nodal loads
        # of the same pressure): 1e4 uniform grains at four orientations, the resolutions
        # at theta = 60, the graded specimens, and a pad half as wide
        seeds = (1,) if args.quick else (1, 2, 3)
        pad = lambda n, t, seed, **kw: results.append(
            one_case(build, out, n, t, seed, args.fem_n, load="pad", fem_load="pad", **kw))
        for t in (60, 0, 90, 30):
            for seed in seeds:
                pad(10000, t, seed, png=(seed == 1 and t != 30))
        for n in sizes:
            if n != 10000:
                for seed in seeds:
                    pad(n, 60, seed, png=False)
        for t in (60, 0, 90):
            for n, grade in GRADED:
                pad(n, t, 1, grade=grade, png=(n == GRADED[-1][0]))
            for seed in seeds:
                pad(10000, t, seed, radius=PAD / 2, png=False)
        with open(resfile, "w") as f:
            json.dump(results, f, indent=1)
    if len(results) > 1:
        plot_error_vs_time(results, os.path.join(out, "pointload_error_vs_time.png"))
    if args.figures:
        os.makedirs(args.figures, exist_ok=True)
        if args.mode != "plot":
            shutil.copy(resfile, os.path.join(args.figures, "pointload_results.json"))
        for fn in os.listdir(out):
            if fn.endswith(".png") and ("_n10000_s1." in fn or "_n10000_s1_pin" in fn or
                                        "_n10000_s1_pad" in fn or "graded" in fn or
                                        "vs_time" in fn):
                shutil.copy(os.path.join(out, fn), args.figures)


if __name__ == "__main__":
    main()
