"""atom_style grain: read_data, write_data, restart, MPI, and bad input.

Acceptance tests of the foundation issue: a 1000-grain cylinder read with 1 and 2 MPI
ranks gives the same totals; write_data -> read_data and restart preserve every value;
malformed data files stop with a LAMMPS error that names the problem.
"""
import os
import re
import shutil

import numpy as np
import pytest

import ldemtest
from ldemtest import READ_DATA, cube_lattice, parse_data, run_lammps, run_voronoi

HEAD = """units si
atom_style grain
atom_modify map array
boundary s s s
comm_modify cutoff 0.02
"""

TOTALS = """
bond_style zero
bond_coeff *
compute p all property/atom volume inertia1 inertia2 inertia3 nfaces nvertices
compute s all reduce sum c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6]
variable mass equal mass(all)
thermo_style custom step atoms c_s[1]
run 0 post no
print "TOTALS $(count(all)) $(v_mass:%.17g) $(c_s[1]:%.17g) $(c_s[2]:%.17g) $(c_s[3]:%.17g) $(c_s[4]:%.17g) $(c_s[5]:%.0f) $(c_s[6]:%.0f) $(bonds:%.0f)"
"""


def totals(res):
    assert res.returncode == 0, res.output[-3000:]
    m = re.search(r"^TOTALS (.*)$", res.stdout, re.M)
    assert m, res.stdout[-2000:]
    return np.array([float(v) for v in m.group(1).split()])


@pytest.fixture(scope="module")
def cylinder(tmp_path_factory):
    """The Asan specimen size: a 54 x 135 mm cylinder of about 1000 grains."""
    d = tmp_path_factory.mktemp("cyl")
    run_voronoi(["--cylinder", 0.054, 0.135, "--grains", 1000, "--seed", 7,
                 "--cleavage-angle", 30, "--cleavage-axis", "y", "-o", "cyl.data"], d)
    return d / "cyl.data"


def sections_by_id(path):
    """Map section -> {key: values} with numeric values, keyed the way each section is."""
    header, sec = parse_data(path)
    out = {"header": header}
    for name, rows in sec.items():
        table = {}
        for w in rows:
            if name in ("Atoms", "Grains", "Velocities"):
                table[int(w[0])] = np.array([float(v) for v in w[1:]])
            elif name == "Bonds":
                key = (int(w[2]), int(w[3]))
                table[key] = int(w[1])
            elif name in ("Vertices", "Faces"):
                table[(int(w[0]), int(w[1]))] = np.array([float(v) for v in w[2:]])
        out[name] = table
    return out


def assert_same_data(a, b, rtol=1e-12, atol_scale=1e-12):
    A, B = sections_by_id(a), sections_by_id(b)
    for key in ("atoms", "bonds", "vertices", "faces"):
        assert A["header"][key] == B["header"][key], key
    for name in ("Atoms", "Bonds", "Grains", "Vertices", "Faces"):
        assert set(A[name]) == set(B[name]), name
        for k, va in A[name].items():
            vb = B[name][k]
            if name == "Atoms":
                va, vb = va[:7], vb[:7]    # image flags may differ
            if name == "Bonds":
                assert va == vb
                continue
            scale = np.maximum(np.abs(va), np.abs(vb))
            if name == "Vertices":
                scale = np.maximum(scale, 1e-3)    # absolute floor: 1e-15 m on mm grains
            if name == "Atoms":
                scale[4:7] = np.maximum(scale[4:7], 1e-3)
            if name == "Grains":
                scale[3:] = np.maximum(scale[3:], 1.0)    # unit quaternion and unit normal
            np.testing.assert_array_less(np.abs(va - vb), rtol * scale + 1e-300,
                                         err_msg=f"{name} {k}")


# ---------------------------------------------------------------------------


def test_cube_lattice_analytic(tmp_path):
    """Cube grains written independently of the pre-processor: exact totals."""
    a, n = 0.01, (4, 3, 2)
    (tmp_path / "c.data").write_text(cube_lattice(*n, a=a))
    res = run_lammps(HEAD + READ_DATA.format(file="c.data") + TOTALS, tmp_path)
    t = totals(res)
    N = n[0] * n[1] * n[2]
    m = 2500 * a**3
    assert t[0] == N
    assert t[1] == pytest.approx(N * m, rel=1e-14)
    assert t[2] == pytest.approx(N * a**3, rel=1e-14)
    for k in (3, 4, 5):
        assert t[k] == pytest.approx(N * m * a * a / 6, rel=1e-14)
    assert t[6] == 6 * N and t[7] == 8 * N
    nb = (n[0] - 1) * n[1] * n[2] + n[0] * (n[1] - 1) * n[2] + n[0] * n[1] * (n[2] - 1)
    assert t[8] == nb


def test_lmp_lists_ldem():
    import subprocess
    from ldemtest import LMP
    out = subprocess.run([LMP, "-h"], capture_output=True, text=True).stdout
    pkgs = out.split("Installed packages:")[1].split("List of individual style options")[0]
    assert "LDEM" in pkgs.split()
    for style in ("grain",):
        assert re.search(rf"\b{re.escape(style)}\b", out.split("Atom styles:")[1].split("Integrate")[0])


def test_python_module(tmp_path):
    """LAMMPS' Python module, from /usr/bin/python3, runs an LDEM input."""
    from lammps import lammps
    (tmp_path / "c.data").write_text(cube_lattice(2, 2, 2, a=0.01))
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none"])
        assert "LDEM" in lmp.installed_packages
        lmp.commands_string(HEAD + READ_DATA.format(file="c.data"))
        assert lmp.get_natoms() == 8
        lmp.commands_string("compute p all property/atom volume\ncompute s all reduce sum c_p\n"
                            "bond_style zero\nbond_coeff *\nrun 0 post no")
        assert lmp.extract_compute("s", 0, 0) == pytest.approx(8e-6, rel=1e-14)
        lmp.close()
    finally:
        os.chdir(cwd)


def test_cylinder_1_vs_2_ranks(cylinder, tmp_path):
    shutil.copy(cylinder, tmp_path / "cyl.data")
    script = HEAD + READ_DATA.format(file="cyl.data") + TOTALS
    t1 = totals(run_lammps(script, tmp_path, nprocs=1))
    t2 = totals(run_lammps(script, tmp_path, nprocs=2))
    assert t1[0] == t2[0] > 900
    np.testing.assert_allclose(t2, t1, rtol=1e-12)
    # the grains fill the specimen: volume of the equal-area prism = cylinder volume
    assert t1[2] == pytest.approx(np.pi * 0.027**2 * 0.135, rel=1e-10)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_write_read_round_trip(cylinder, tmp_path, nprocs):
    """read_data -> write_data -> read_data -> write_data, and restart, keep every value;
    grains moved across the rank boundary keep theirs too."""
    shutil.copy(cylinder, tmp_path / "cyl.data")
    script = HEAD + READ_DATA.format(file="cyl.data") + """
bond_style zero
bond_coeff *
write_data w1.data
write_restart w1.restart
"""
    res = run_lammps(script, tmp_path, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    assert_same_data(tmp_path / "cyl.data", tmp_path / "w1.data")

    script2 = HEAD + "bond_style zero\n" + READ_DATA.format(file="w1.data") + """
write_data w2.data
"""
    res = run_lammps(script2, tmp_path, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    assert_same_data(tmp_path / "w1.data", tmp_path / "w2.data")

    script3 = """read_restart w1.restart
bond_style zero
bond_coeff *
write_data w3.data
"""
    res = run_lammps(script3, tmp_path, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    assert_same_data(tmp_path / "w1.data", tmp_path / "w3.data")


def test_migration_keeps_grains(cylinder, tmp_path):
    """Grains that cross from one rank to the other carry their polyhedra."""
    shutil.copy(cylinder, tmp_path / "cyl.data")
    script = HEAD + "processors * 1 1\n" + READ_DATA.format(file="cyl.data") + """
bond_style zero
bond_coeff *
change_box all x final -0.1 0.1 boundary f s s
displace_atoms all move 0.04 0 0 units box
run 0 post no
displace_atoms all move -0.04 0 0 units box
write_data moved.data
"""
    r1 = run_lammps(script.replace("moved.data", "m1.data"), tmp_path, nprocs=1)
    assert r1.returncode == 0, r1.output[-3000:]
    r2 = run_lammps(script.replace("moved.data", "m2.data"), tmp_path, nprocs=2)
    assert r2.returncode == 0, r2.output[-3000:]
    assert "2 by 1 by 1" in r2.output
    assert_same_data(tmp_path / "cyl.data", tmp_path / "m2.data", rtol=1e-11)
    assert_same_data(tmp_path / "m1.data", tmp_path / "m2.data")


# ---------------------------------------------------------------------------
# bad input: a LAMMPS error that names the problem, no crash, no hang


def edit_data(text, section, fn):
    """Apply fn to the list of lines of one section."""
    lines = text.split("\n")
    i = [l.split("#")[0].strip() for l in lines].index(section)
    j = i + 2
    k = j
    while k < len(lines) and lines[k].strip():
        k += 1
    body = fn(lines[j:k])
    return "\n".join(lines[:j] + body + lines[k:])


def drop_section(text, section):
    lines = text.split("\n")
    i = [l.split("#")[0].strip() for l in lines].index(section)
    k = i + 2
    while k < len(lines) and lines[k].strip():
        k += 1
    return "\n".join(lines[:i] + lines[k + 1:])


def set_field(line, idx, value):
    w = line.split()
    w[idx] = value
    return " ".join(w)


BAD = {
    "missing Grains section": (lambda t: drop_section(t, "Grains"),
                               r"grain 1 has no Grains entry; is the Grains section missing"),
    "missing Faces section": (lambda t: drop_section(t, "Faces"), r"have no polyhedron"),
    "truncated Grains line": (lambda t: edit_data(t, "Grains", lambda L: [L[0][:40]] + L[1:]),
                              r"Grains section: the line of grain 1 has \d+ values, expected 11"),
    "truncated Atoms line": (lambda t: edit_data(t, "Atoms", lambda L: L[:3] + [" ".join(L[3].split()[:5])] + L[4:]),
                             r"Incorrect format .*Atoms"),
    "negative volume": (lambda t: edit_data(t, "Atoms", lambda L: [set_field(L[0], 2, "-1e-9")] + L[1:]),
                        r"Invalid volume -1e-09 of grain 1 in the Atoms section"),
    "bond to missing grain": (lambda t: edit_data(t, "Bonds", lambda L: [set_field(L[0], 3, "99999")] + L[1:]),
                              r"Invalid atom ID in Bonds section"),
    "face uses missing vertex": (lambda t: edit_data(t, "Faces", lambda L: [set_field(L[0], 5, "77")] + L[1:]),
                                 r"Faces section: face 0 of grain 1 uses vertex 77"),
    "grain line for missing grain": (lambda t: edit_data(t, "Grains", lambda L: [set_field(L[0], 0, "99999")] + L[1:]),
                                     r"Grains section of data file refers to grain 99999, which does not exist"),
    "degenerate cell": (lambda t: edit_data(t, "Vertices", lambda L: [set_field(L[0], 2, "0.5")] + L[1:]),
                        r"the polyhedron of grain 1 is invalid"),
    "not a number": (lambda t: edit_data(t, "Grains", lambda L: [set_field(L[0], 1, "nan")] + L[1:]),
                     r"Expected floating point|non-positive moment"),
    "no vertices header": (lambda t: t.replace(" vertices\n", " something\n", 1),
                           r"Unknown identifier in data file|no 'N vertices' header"),
    # values that parse but do not belong to the polyhedron
    "mass x1000": (lambda t: edit_data(t, "Atoms", lambda L: [set_field(L[0], 3, repr(1000 * float(L[0].split()[3])))] + L[1:]),
                   r"grain 1 is invalid: its principal moments from the polyhedron and the mass"),
    "inertia x1000": (lambda t: edit_data(t, "Grains", lambda L: [set_field(L[0], 1, repr(1000 * float(L[0].split()[1])))] + L[1:]),
                      r"grain 1 is invalid: its principal moments .* Grains section gives"),
    "h = 1e300": (lambda t: edit_data(t, "Faces", lambda L: [set_field(L[0], 3, "1e300")] + L[1:]),
                  r"face 0 has a nucleus distance h = 1e\+300"),
    "contact radius 1 m": (lambda t: edit_data(t, "Atoms", lambda L: [set_field(L[0], 4, "1.0")] + L[1:]),
                           r"its contact radius 1 .* exceeds twice the distance"),
    "duplicate grain ID": (lambda t: edit_data(t, "Atoms", lambda L: [L[0], set_field(L[1], 0, L[0].split()[0])] + L[2:]),
                           r"Atoms section of data file: grain ID 1 is given twice"),
    "atom type out of range": (lambda t: edit_data(t, "Atoms", lambda L: [set_field(L[0], 1, "5")] + L[1:]),
                               r"Invalid atom type"),
    "faces count one short": (lambda t: re.sub(r"^(\d+) faces$", lambda m: f"{int(m.group(1)) - 1} faces", t, count=1, flags=re.M),
                              r"grain 12 is invalid: its faces do not close: \d+ edges belong to one face only, so a face is missing"),
    "vertices count one short": (lambda t: re.sub(r"^(\d+) vertices$", lambda m: f"{int(m.group(1)) - 1} vertices", t, count=1, flags=re.M),
                                 r"Unknown identifier in data file: 12 7 "),
    "non-convex grain": (lambda t: nudge_vertex(t, 1e-6),
                         r"grain 1 is invalid: it is not convex: vertex 0 lies"),
}


def nudge_vertex(text, eps):
    """Move vertex 0 of grain 1 radially outwards from the grain's centre by eps of its
    distance: the cube is then (barely) non-convex, its volume and inertia change by less
    than the other checks' tolerances."""
    centre = [float(v) for v in _first_atom_xyz(text)]

    def fn(L):
        w = L[0].split()
        assert w[0] == "1" and w[1] == "0"
        p = [float(v) for v in w[2:5]]
        q = [c + (a - c) * (1 + eps) for a, c in zip(p, centre)]
        return [" ".join(w[:2] + [repr(v) for v in q])] + L[1:]
    return edit_data(text, "Vertices", fn)


def _first_atom_xyz(text):
    lines = text.split("\n")
    i = [l.split("#")[0].strip() for l in lines].index("Atoms")
    return lines[i + 2].split()[5:8]


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input(tmp_path, case):
    edit, message = BAD[case]
    text = cube_lattice(3, 2, 2, a=0.01)
    (tmp_path / "bad.data").write_text(edit(text))
    script = HEAD + READ_DATA.format(file="bad.data") + """
bond_style zero
bond_coeff *
run 0 post no
"""
    res = run_lammps(script, tmp_path, timeout=60)
    assert res.returncode != 0
    assert "Segmentation" not in res.output and "signal" not in res.output.lower()
    msg = res.error_message()
    assert msg is not None, res.output[-2000:]
    assert re.search(message, msg), msg


def test_a_quaternion_that_does_not_match_the_polyhedron_is_an_error(cylinder, tmp_path):
    """A Voronoi grain (not a cube, whose inertia is the same about every axis) given the
    identity quaternion instead of its own: its body-frame inertia is not diagonal."""
    text = open(cylinder).read()
    bad = edit_data(text, "Grains", lambda L: [" ".join(L[0].split()[:4] + ["1", "0", "0", "0"] +
                                                        L[0].split()[8:])] + L[1:])
    (tmp_path / "bad.data").write_text(bad)
    res = run_lammps(HEAD + READ_DATA.format(file="bad.data") +
                     "\nbond_style zero\nbond_coeff *\nrun 0 post no\n", tmp_path, timeout=60)
    assert res.returncode != 0
    assert re.search(r"off-diagonal terms .* the quaternion of the Grains section",
                     res.error_message() or ""), res.output[-2000:]


def test_grains_are_sorted_in_space_without_a_pair_style(cylinder, tmp_path):
    """Without a pair cutoff LAMMPS would switch atom sorting off and leave the grains in
    data-file order (random in space).  atom_style grain sorts them along a Hilbert curve
    through cells of one mean grain size (the default), or in LAMMPS' row-major bins of one
    grain size ("atom_style grain sort bins"); atom_modify sort 0 0 turns sorting off.
    Measured by the memory distance |i - j| (positions in the atom arrays) of the two grains
    of every bond, which is what the bond loop reads: the Hilbert order keeps bonded grains
    close in all three directions, the row-major order only along x (a neighbour in z lies
    a layer of bins away)."""
    shutil.copy(cylinder, tmp_path / "cyl.data")

    def order(style, extra):
        script = HEAD.replace("atom_style grain", style) + extra + \
            READ_DATA.format(file="cyl.data") + """
bond_style rbsn/aniso
bond_coeff * 60e9
run 0 post no
write_dump all custom order.dump id x y z
write_data order.data nocoeff
"""
        res = run_lammps(script, tmp_path)
        assert res.returncode == 0, res.output[-2000:]
        rows = np.loadtxt(tmp_path / "order.dump", skiprows=9)
        where = {int(t): k for k, t in enumerate(rows[:, 0])}
        bonds = parse_data(tmp_path / "order.data")[1]["Bonds"]
        dist = np.array([abs(where[int(b[2])] - where[int(b[3])]) for b in bonds])
        gap = np.median(np.linalg.norm(np.diff(rows[:, 1:4], axis=0), axis=1))
        return gap, dist, res.output

    grain = (np.pi * 0.027**2 * 0.135 / 1000) ** (1 / 3)
    gap_h, dist_h, out = order("atom_style grain", "")
    assert "sorted along a Hilbert curve every 1000 steps in cells of" in out
    gap_b, dist_b, out = order("atom_style grain sort bins", "")
    assert "sorted every 1000 steps in bins of one mean grain size" in out
    gap_off, dist_off, out = order("atom_style grain", "atom_modify sort 0 0.0\n")
    assert "sorted" not in out
    print(f"SORT median bond distance: hilbert {np.median(dist_h):g}, bins "
          f"{np.median(dist_b):g}, unsorted {np.median(dist_off):g}; gap/grain "
          f"{gap_h / grain:.2f} {gap_b / grain:.2f} {gap_off / grain:.2f}")
    # data-file order: neighbours in memory are half the specimen apart, bonded grains a
    # third of the grains apart; either sort: neighbours in memory within about a grain
    assert gap_off > 4 * grain
    assert gap_h < 2 * grain and gap_b < 2 * grain
    assert np.median(dist_off) > 200
    # the Hilbert order: half the bonds within a few grains in memory, several times closer
    # than the row-major order (whose z neighbours lie nx * ny bins, about 25 grains, away)
    assert np.median(dist_h) < 16
    assert np.median(dist_h) < np.median(dist_b) / 2


def test_ghost_cutoff_from_the_longest_bond_without_comm_modify(cylinder, tmp_path):
    """Without a pair style and without comm_modify cutoff, LAMMPS takes the ghost cutoff
    from the bond style's estimate of the longest bond: 1.1 times it plus the skin.  The
    estimate looks the partners up by tag right after the Hilbert sort of the run's setup;
    with the atom map left pointing to the old slots it measured grains that are not
    bonded (up to the specimen's size), and every rank held the other's grains as ghosts.
    With an explicit cutoff above the longest bond LAMMPS must not warn either."""
    shutil.copy(cylinder, tmp_path / "cyl.data")
    header, sec = parse_data(tmp_path / "cyl.data")
    pos = {int(r[0]): np.array(r[5:8], dtype=float) for r in sec["Atoms"]}
    longest = max(np.linalg.norm(pos[int(b[2])] - pos[int(b[3])]) for b in sec["Bonds"])
    assert 0.005 < longest < 0.02

    def run(head):
        script = head + READ_DATA.format(file="cyl.data") + """
bond_style rbsn/aniso
bond_coeff * 60e9
fix nve all nve/grain
run 0 post no
info communication
run 10
"""
        res = run_lammps(script, tmp_path, nprocs=2)
        assert res.returncode == 0, res.output[-2000:]
        return res

    res = run(HEAD.replace("comm_modify cutoff 0.02\n", ""))
    cut = float(re.search(r"Communication cutoff = (\S+)", res.output).group(1))
    skin = 0.001     # LAMMPS' default neighbour skin in units si
    assert cut == pytest.approx(1.1 * longest + skin, rel=1e-9)
    nghost = float(re.search(r"Nghost:\s+(\S+) ave", res.output).group(1))
    # the ghosts of a layer of about two grain sizes on each side of the cut
    assert nghost < 0.3 * 1000 / 2
    assert "Communication cutoff" not in re.sub(r"Communication cutoff = .*", "", res.output)
    res = run(HEAD)      # comm_modify cutoff 0.02
    assert "WARNING: Communication cutoff" not in res.output


def test_hilbert_sort_follows_atom_modify_and_stays_the_last_fix(cylinder, tmp_path):
    """The Hilbert sort runs in the pre_exchange of the internal fix LDEM_SORT, which must
    come after every other fix (fix neigh/history, for one, moves contact histories out of
    its neighbour list there).  A fix defined after a run moves LDEM_SORT behind it at the
    next run; atom_modify sort 0 0 between runs removes it, atom_modify sort N brings it back
    at the new interval; a restart file keeps it."""
    shutil.copy(cylinder, tmp_path / "cyl.data")
    res = run_lammps(HEAD + READ_DATA.format(file="cyl.data") + """
bond_style rbsn/aniso
bond_coeff * 60e9
fix nve all nve/grain
run 0 post no
fix late all viscous 1e-9
run 0 post no
info fixes
atom_modify sort 0 0.0
run 0 post no
info fixes
atom_modify sort 100 0.002
run 0 post no
info fixes
write_restart s.restart
""", tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    # the restart file carries the request (interval and cell size)
    res2 = run_lammps("read_restart s.restart\nbond_style rbsn/aniso\nbond_coeff * 60e9\n"
                      "run 0 post no\n", tmp_path, name="in.second")
    assert res2.returncode == 0, res2.output[-2000:]
    assert "sorted along a Hilbert curve every 100 steps in cells of 0.002" in res2.output
    blocks, cur = [], None
    for ln in res.output.splitlines():
        m = re.match(r"Fix\[\s*(\d+)\]:\s+(\S+),", ln)
        if m:
            if m.group(1) == "0":
                cur = []
                blocks.append(cur)
            cur.append(m.group(2))
    assert len(blocks) == 3, res.output[-2000:]
    assert blocks[0][-2:] == ["late", "LDEM_SORT"]
    assert "LDEM_SORT" not in blocks[1]
    assert blocks[2][-1] == "LDEM_SORT"
    msgs = re.findall(r"sorted along a Hilbert curve every (\d+) steps", res.output)
    assert msgs == ["1000", "100"], msgs


@pytest.mark.parametrize("args,message", [
    ("sort", "atom_style grain sort"),
    ("sort morton", "atom_style grain sort morton: unknown order (use hilbert or bins)"),
    ("order hilbert", "atom_style grain: unknown keyword order (the only keyword is sort)"),
])
def test_atom_style_grain_sort_keyword_is_checked(tmp_path, args, message):
    res = run_lammps(HEAD.replace("atom_style grain", "atom_style grain " + args) +
                     "region b block 0 1 0 1 0 1\ncreate_box 1 b\n", tmp_path)
    assert res.returncode != 0
    assert message in (res.error_message() or res.output), res.output[-1500:]


def test_restart2data_on_one_rank(cylinder, tmp_path):
    """lmp -restart2data (write_data without init) writes the vertex and face counts."""
    import subprocess
    shutil.copy(cylinder, tmp_path / "cyl.data")
    res = run_lammps(HEAD + READ_DATA.format(file="cyl.data") + """
bond_style zero
bond_coeff *
write_restart c.restart
""", tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    proc = subprocess.run([ldemtest.LMP, "-restart2data", "c.restart", "r2d.data", "-log", "none"],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    head_a, _ = parse_data(tmp_path / "cyl.data")
    head_b, _ = parse_data(tmp_path / "r2d.data")
    assert head_b["vertices"] == head_a["vertices"] > 0
    assert head_b["faces"] == head_a["faces"] > 0
    assert_same_data(tmp_path / "cyl.data", tmp_path / "r2d.data")


# ---------------------------------------------------------------------------
# a damaged grain record in a restart file (LAMMPS' generic reader trusts its counts)

DAMAGE = [
    # (what, offset in doubles from the record start or 'shape', value packer, message)
    ("record length", 0, ("d", 5.0), "its length is 5"),
    ("bond count", 11, ("q", 10 ** 6), "has 1000000 bonds, the most a grain has"),
    ("bond partner", 12 + 5, ("q", -4), "has type"),            # bond_atom[5] of 5+ bonds
    ("atom type", 5, ("q", 7), "has atom type 7 of 1"),
    ("quaternion", "quat", ("d", 3.0), "has a quaternion of norm"),
    ("polyhedron", "shape+1", ("d", float("nan")), "does not decode"),
]


@pytest.mark.parametrize("what,where,value,message", DAMAGE)
def test_a_damaged_restart_record_is_an_error(tmp_path, what, where, value, message):
    """One value of grain 1's record in a restart file changed: a LAMMPS error naming the
    grain record, not a write past the per-atom arrays (a bond count of 1e6 used to crash
    in AtomVec::unpack_restart) or a grain with an empty polyhedron."""
    import struct
    (tmp_path / "lat.data").write_text(cube_lattice(3, 2, 2, a=0.01))
    res = run_lammps(ldemtest.LATTICE_HEAD + READ_DATA.format(file="lat.data") + """
bond_style rbsn/aniso
bond_coeff * 1e10
write_dump all custom x.dump id x y z modify sort id format float %.17g
write_restart lat.restart
""", tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    x1 = np.loadtxt(tmp_path / "x.dump", skiprows=9)[0, 1:4]
    data = bytearray((tmp_path / "lat.restart").read_bytes())
    pat = struct.pack("<3d", *x1)
    # grain 1's record: its x, preceded by the record length, followed by its ID (1)
    starts = []
    k = data.find(pat)
    while k >= 8:
        size = struct.unpack("<d", data[k - 8:k])[0]
        if 32 <= size < 1e5 and size == int(size) and \
                struct.unpack("<q", data[k + 24:k + 32])[0] == 1:
            starts.append(k - 8)
        k = data.find(pat, k + 1)
    assert len(starts) == 1, starts
    start = starts[0]
    nb = struct.unpack("<q", data[start + 88:start + 96])[0]
    assert nb >= 3
    ms = 12 + 2 * nb + 19                           # the polyhedron's encoding
    off = {"quat": 12 + 2 * nb + 8, "shape+1": ms + 1}.get(where, where)
    fmt, v = value
    data[start + 8 * off:start + 8 * off + 8] = struct.pack("<" + fmt, v)
    (tmp_path / "bad.restart").write_bytes(bytes(data))
    res = run_lammps("read_restart bad.restart\n", tmp_path, name="in.bad")
    assert res.returncode != 0
    msg = res.error_message() or ""
    assert "a grain record of the restart file is damaged" in msg and message in msg, \
        res.output[-2000:]


def test_a_restart_file_of_another_record_layout_is_an_error(tmp_path):
    """The bond records travel in restart files in the memory layout of the build that
    wrote them; a file of another layout (an older LDEM build) is refused by name, and the
    layout's own file round trip (write_restart -> read_restart -> run) gives the same
    forces as the run without it."""
    import struct
    (tmp_path / "lat.data").write_text(cube_lattice(3, 2, 2, a=0.01))
    run = """bond_coeff * 1e10
fix nve all nve/grain
timestep 1e-7
run 3 post no
write_dump all custom f.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g
"""
    res = run_lammps(ldemtest.LATTICE_HEAD + READ_DATA.format(file="lat.data") +
                     "\nbond_style rbsn/aniso\nbond_coeff * 1e10\nrun 0 post no\n"
                     "displace_atoms all random 1e-6 1e-6 1e-6 7 units box\n"
                     "velocity all set 0.01 0 0.002 units box\n"
                     "write_restart lat.restart\n" + run.replace("f.dump", "ref.dump"), tmp_path)
    assert res.returncode == 0, res.output[-3000:]
    res = run_lammps("read_restart lat.restart\n" + run, tmp_path, name="in.again")
    assert res.returncode == 0, res.output[-3000:]
    a, b = (np.loadtxt(tmp_path / f, skiprows=9) for f in ("ref.dump", "f.dump"))
    assert np.abs(a).max() > 0 and np.array_equal(a, b)
    data = bytearray((tmp_path / "lat.restart").read_bytes())
    mark = struct.pack("<i", 0x4C44454D)            # "LDEM", then the layout and its length
    k = data.find(mark)
    assert k > 0 and data.find(mark, k + 1) < 0
    layout, size = struct.unpack("<2i", data[k + 4:k + 12])
    assert layout >= 2 and size > 0
    data[k + 4:k + 8] = struct.pack("<i", 1)
    (tmp_path / "old.restart").write_bytes(bytes(data))
    res = run_lammps("read_restart old.restart\n", tmp_path, name="in.old")
    assert res.returncode != 0
    msg = res.error_message() or ""
    assert "another layout of the bond records (layout 1" in msg and "write_data" in msg, \
        res.output[-2000:]


def test_an_id_given_twice_on_two_ranks_is_an_error(tmp_path):
    """Grain 6's line in the Atoms section given grain 1's ID: the two lie on different
    ranks (a 2 x 1 x 1 grid), where no atom map sees both; LAMMPS' own check (largest ID
    >= number of atoms) passes, the sums of the IDs do not."""
    text = cube_lattice(3, 2, 2, a=0.01)
    bad = edit_data(text, "Atoms", lambda L: L[:5] + [set_field(L[5], 0, "1")] + L[6:])
    (tmp_path / "bad.data").write_text(bad)
    res = run_lammps(HEAD + "processors 2 1 1\n" + READ_DATA.format(file="bad.data") +
                     "\nbond_style zero\nbond_coeff *\nrun 0 post no\n", tmp_path, nprocs=2,
                     timeout=60)
    assert res.returncode != 0
    assert "the grain IDs are not unique" in (res.error_message() or ""), res.output[-2000:]
