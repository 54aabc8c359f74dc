"""Shared helpers for LDEM's whole-LAMMPS tests (run by ctest with /usr/bin/python3).

The environment comes from unittest/CMakeLists.txt: LDEM_LMP (the lmp binary),
LDEM_VORONOI (the pre-processor), LDEM_ROOT (the repository), LDEM_BUILD.
"""
import os
import re
import subprocess
import numpy as np

# The sanitizer build (tools/ldem test --sanitize) preloads the sanitizer runtimes into this
# Python process, which loads the instrumented liblammps.so.  Its children (lmp,
# ldem-voronoi: linked with the runtimes; mpirun: not instrumented, and Open MPI's
# launcher has reports of its own) must not inherit the preload.
if os.environ.get("LDEM_SANITIZE") == "1":
    os.environ.pop("LD_PRELOAD", None)

LMP = os.environ.get("LDEM_LMP", "lmp")
VORONOI = os.environ.get("LDEM_VORONOI", "ldem-voronoi")
ROOT = os.environ.get("LDEM_ROOT", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))

# the head of an input for the small cube lattices of the tests (cube_lattice, a = 0.01 m)
LATTICE_HEAD = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.05
special_bonds lj 0 1 1 coul 0 1 1
"""

READ_DATA = ("read_data {file} fix LDEM_GRAINS NULL Grains "
             "fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces "
             'fix LDEM_GRAINS records "Bond Records"')


class LammpsResult:
    def __init__(self, proc, log):
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr
        self.log = log

    @property
    def output(self):
        return self.stdout + self.stderr

    def error_message(self):
        m = re.search(r"ERROR(?: on proc \d+)?: (.*)", self.output)
        return m.group(1) if m else None


def run_lammps(script, workdir, nprocs=1, timeout=600, name="in.test"):
    """Run an input script with lmp (under mpirun for nprocs > 1)."""
    path = os.path.join(workdir, name)
    with open(path, "w") as f:
        f.write(script)
    cmd = [LMP, "-in", name, "-log", "log.lammps", "-echo", "screen"]
    if nprocs > 1:
        cmd = ["mpirun", "-np", str(nprocs), "--oversubscribe"] + cmd
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout,
                          env=env)
    log = ""
    if os.path.exists(os.path.join(workdir, "log.lammps")):
        with open(os.path.join(workdir, "log.lammps")) as f:
            log = f.read()
    return LammpsResult(proc, log)


def thermo_rows(log):
    """The thermo lines of a LAMMPS log: {step: [values]} (a later line of the same step
    replaces an earlier one; nan and inf are read, so that a test can see them)."""
    num = r"[-+]?(?:nan|inf|[0-9.][-+0-9.eE]*)"
    rows = {}
    for m in re.finditer(rf"^[ \t]*(\d+)((?:[ \t]+{num})+)[ \t]*$", log, re.M | re.I):
        rows[int(m.group(1))] = [float(v) for v in m.group(2).split()]
    return rows


def run_voronoi(args, workdir, timeout=600):
    proc = subprocess.run([VORONOI] + [str(a) for a in args], cwd=workdir, capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


# ---------------------------------------------------------------------------
# data files


def parse_data(path):
    """Parse an LDEM data file into a dict of header counts and section line lists."""
    with open(path) as f:
        lines = f.read().split("\n")
    header, sections, current = {}, {}, None
    names = {"Atoms", "Velocities", "Bonds", "Grains", "Vertices", "Faces", "Masses",
             "Bond Coeffs", "Pair Coeffs", "PairIJ Coeffs"}
    for raw in lines[1:]:
        line = raw.split("#")[0].strip()
        if not line:
            continue
        if line in names:
            current = line
            sections[current] = []
            continue
        if current is None:
            m = re.match(r"^(\S+)\s+(\S+)\s+(\w+ ?\w*)$", line)
            words = line.split()
            if len(words) >= 2 and words[-1] in ("atoms", "bonds", "vertices", "faces"):
                header[words[-1]] = int(words[0])
            elif len(words) >= 3 and words[-2] == "atom" and words[-1] == "types":
                header["atom types"] = int(words[0])
            elif len(words) >= 3 and words[-2] == "bond" and words[-1] == "types":
                header["bond types"] = int(words[0])
            elif len(words) == 4 and words[2].endswith("lo"):
                header[words[2]] = (float(words[0]), float(words[1]))
            continue
        sections[current].append(line.split())
    return header, sections


def cube_lattice(nx, ny, nz, a=1.0, density=2500.0, axis=(0.0, 0.0, 1.0), axes=None):
    """A regular lattice of cube grains of edge a, as the text of an LDEM data file.

    axis: the cleavage normal of every grain; axes: {grain ID: normal} for some grains.

    Written independently of the pre-processor, so that the LAMMPS side can be tested on
    its own (analytic volume, inertia, facets)."""
    n = nx * ny * nz
    ids = {}
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                ids[(i, j, k)] = len(ids) + 1
    V = a ** 3
    m = density * V
    I = m * a * a / 6.0
    r = 0.5 * a
    corners = [(x, y, z) for z in (-0.5, 0.5) for y in (-0.5, 0.5) for x in (-0.5, 0.5)]
    # faces ccw from outside: same table as LDEM::ConvexPolyhedron::box
    faces = [((0, 4, 6, 2), (-1, 0, 0), -1), ((1, 3, 7, 5), (1, 0, 0), -2),
             ((0, 1, 5, 4), (0, -1, 0), -3), ((2, 6, 7, 3), (0, 1, 0), -4),
             ((0, 2, 3, 1), (0, 0, -1), -5), ((4, 5, 7, 6), (0, 0, 1), -6)]
    atoms, grains, verts, flines, bonds = [], [], [], [], []
    for (i, j, k), gid in ids.items():
        c = ((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a)
        atoms.append(f"{gid} 1 {V:.17g} {m:.17g} {r:.17g} {c[0]:.17g} {c[1]:.17g} {c[2]:.17g}")
        ax = np.asarray((axes or {}).get(gid, axis), dtype=float)
        ax = ax / np.linalg.norm(ax)
        grains.append(f"{gid} {I:.17g} {I:.17g} {I:.17g} 1 0 0 0 {ax[0]:.17g} {ax[1]:.17g} {ax[2]:.17g}")
        for q, (x, y, z) in enumerate(corners):
            verts.append(f"{gid} {q} {c[0] + x * a:.17g} {c[1] + y * a:.17g} {c[2] + z * a:.17g}")
        for fi, (loop, nrm, btag) in enumerate(faces):
            nb = (i + nrm[0], j + nrm[1], k + nrm[2])
            tag = ids.get(nb, btag)
            h = a
            flines.append(f"{gid} {fi} {tag} {h:.17g} 4 " + " ".join(map(str, loop)))
            if tag > gid:
                bonds.append((gid, tag))
    out = ["LDEM grains: cube lattice written by unittest/python/ldemtest.py", "",
           f"{n} atoms", "1 atom types", f"{len(bonds)} bonds", "1 bond types",
           f"{len(verts)} vertices", f"{len(flines)} faces", "",
           f"{-0.5 * a} {(nx + 0.5) * a} xlo xhi", f"{-0.5 * a} {(ny + 0.5) * a} ylo yhi",
           f"{-0.5 * a} {(nz + 0.5) * a} zlo zhi", "", "Atoms # grain", ""] + atoms
    out += ["", "Bonds", ""] + [f"{b + 1} 1 {p} {q}" for b, (p, q) in enumerate(bonds)]
    out += ["", "Grains", ""] + grains + ["", "Vertices", ""] + verts
    out += ["", "Faces", ""] + flines + [""]
    return "\n".join(out)


# ---------------------------------------------------------------------------
# grain geometry from a data file


class Grains:
    """Per-grain geometry of an LDEM data file (lab frame), indexed by atom ID."""

    def __init__(self, path):
        header, sec = parse_data(path)
        self.header = header
        self.ids = np.array(sorted(int(w[0]) for w in sec["Atoms"]))
        idx = {g: k for k, g in enumerate(self.ids)}
        n = len(self.ids)
        self.x = np.zeros((n, 3))
        self.volume = np.zeros(n)
        self.mass = np.zeros(n)
        for w in sec["Atoms"]:
            k = idx[int(w[0])]
            self.volume[k], self.mass[k] = float(w[2]), float(w[3])
            self.x[k] = [float(v) for v in w[5:8]]
        self.quat = np.zeros((n, 4))
        self.inertia = np.zeros((n, 3))
        for w in sec["Grains"]:
            k = idx[int(w[0])]
            self.inertia[k] = [float(v) for v in w[1:4]]
            self.quat[k] = [float(v) for v in w[4:8]]
        self.verts = [dict() for _ in range(n)]
        for w in sec["Vertices"]:
            self.verts[idx[int(w[0])]][int(w[1])] = np.array([float(v) for v in w[2:5]])
        self.faces = [[] for _ in range(n)]    # (neighbour, h, vertex indices)
        for w in sec["Faces"]:
            nv = int(w[4])
            self.faces[idx[int(w[0])]].append((int(w[2]), float(w[3]), [int(v) for v in w[5:5 + nv]]))
        self.bonds = [(int(w[2]), int(w[3])) for w in sec.get("Bonds", [])]
        self.index = idx

    def interior(self):
        """Indices of grains whose faces are all bonded (no specimen surface)."""
        return np.array([k for k in range(len(self.ids)) if all(t > 0 for t, _, _ in self.faces[k])])

    def facet(self, k, f):
        """Area, centroid and unit normal of face f of grain k."""
        loop = np.array([self.verts[k][v] for v in self.faces[k][f][2]])
        o = loop[0]
        avec, c = np.zeros(3), np.zeros(3)
        for a, b in zip(loop[1:-1], loop[2:]):
            cr = np.cross(a - o, b - o)
            avec += cr
            c += np.linalg.norm(cr) * (o + a + b) / 3.0
        area = 0.5 * np.linalg.norm(avec)
        return area, c / (2 * area), avec / np.linalg.norm(avec)

    def nuclei(self):
        """Voronoi nuclei: the point at distance h/2 from every face plane (least squares)."""
        out = np.zeros((len(self.ids), 3))
        for k in range(len(self.ids)):
            A, b = [], []
            for f, (_, h, _) in enumerate(self.faces[k]):
                _, c, nrm = self.facet(k, f)
                A.append(nrm)
                b.append(nrm @ c - 0.5 * h)
            out[k] = np.linalg.lstsq(np.array(A), np.array(b), rcond=None)[0]
        return out


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def rot_quat(R):
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    from scipy.spatial.transform import Rotation
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def expm_skew(W):
    """Rotation matrix exp(W) of a skew-symmetric 3x3 matrix (Rodrigues)."""
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    th = np.linalg.norm(w)
    if th < 1e-300:
        return np.eye(3)
    K = W / th
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


# ---------------------------------------------------------------------------
# driving LAMMPS through its Python module (one process)


def open_lammps(workdir, head, data, setup):
    """A LAMMPS instance (Python module) that ran head, read_data of data, then setup."""
    from lammps import lammps
    cwd = os.getcwd()
    os.chdir(workdir)
    try:
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        lmp.commands_string(head + READ_DATA.format(file=str(data)) + "\n" + setup)
    finally:
        os.chdir(cwd)
    return lmp


def impose(lmp, grains, F, Q, N=None):
    """Move every grain rigidly so that its nucleus follows x -> F x, rotating it by Q."""
    if N is None:
        N = grains.nuclei()
    qQ = rot_quat(Q)
    ids = lmp.numpy.extract_atom("id")
    x = lmp.numpy.extract_atom("x")
    quat = lmp.numpy.extract_atom("quat")
    for k in range(lmp.extract_global("nlocal")):
        g = grains.index[int(ids[k])]
        x[k][:] = F @ N[g] + Q @ (grains.x[g] - N[g])
        quat[k][:] = quat_mul(qQ, grains.quat[g])
