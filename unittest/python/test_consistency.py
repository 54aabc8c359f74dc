"""The consistency matrix: the same run on 1, 2 and 3 ranks (3 oversubscribed on 2 cores),
with newton bond on and off, straight through, through write_restart + read_restart
half-way, and through write_data + read_data half-way; and on 1 and 2 ranks with the
grains re-sorted in memory every third step (Hilbert order and LAMMPS' bins), or once,
at the setup of the second half (from the data file's order to Hilbert order).

Six scenes on the same 150-grain Voronoi specimen, stretched and sheared by an initial
velocity field: plain springs (elastic), springs + fix fictitious-stress in each force
form (average, symmetric, symmetric with slivers), breakable bonds with frictional facet contacts and pair
contacts (fracture), and the same with fix cleavage-split (splitting).

What must hold, against the 1-rank, newton-on, uninterrupted run:
- elastic and fictitious: velocities, forces and torques equal to 1e-10 of their largest
  value.  Ranks change only the order in which forces are summed (round-off of 1e-16,
  amplified by the lattice's stiffness over 40 steps); restart and data files carry every
  double exactly.
- fracture and splitting: a different summation order may tip a bond that sits at its
  strength to the next step, and the cascade that follows differs; the statistics must
  agree within the stated tolerances (broken bonds within max(3, 5 %), splits within
  max(2, 10 %)).
- always: no lost grain (atoms = initial + splits), every bond listed once (no lost or
  doubled bond: the bond count equals the number of distinct grain pairs in the Bonds
  section written at the end, and it is the initial count plus what the splits added).
"""

import numpy as np
import pytest

from ldemtest import READ_DATA, parse_data, run_lammps, run_voronoi, thermo_rows

L = 0.03                      # specimen edge (m)
E_R = 60e9
DT = 4.0e-8                   # time step (s); checked against compute grain/timestep
STEPS = 20                    # steps before and after the interruption
BREAK = "sigma_t 3e6 c 8e6 phi 25 kc 2e9 phi_r 20"
TI = "fix fs all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3"
PAIR = """pair_style granular
pair_coeff * * hooke 2e9 0.0 tangential linear_history 2e9 0.0 0.36 damping viscoelastic
neighbor 0.0005 bin
neigh_modify every 1 delay 0 check yes
"""
SCENES = {
    "elastic": dict(bond=f"bond_coeff * {E_R}", fixes="", pair="", rate=40.0),
    "fictitious": dict(bond=f"bond_coeff * {E_R}", fixes=TI + "\n", pair="", rate=40.0),
    "symmetric": dict(bond=f"bond_coeff * {E_R}", fixes=TI + " force symmetric\n", pair="",
                      rate=40.0),
    # the sliver term: per-grain sliver tensors that move with the grains and are made
    # again after a restart or read_data, its force matrix forwarded to the ghosts
    "slivers": dict(bond=f"bond_coeff * {E_R}", fixes=TI + " force symmetric slivers yes\n",
                    pair="", rate=40.0),
    "fracture": dict(bond=f"bond_coeff * {E_R} {BREAK}", fixes=TI + "\n", pair=PAIR,
                     rate=150.0),
    "split": dict(bond=f"bond_coeff * {E_R} {BREAK}",
                  fixes=TI + "\nfix split all cleavage-split 2e6 5e6 20 every 2\n",
                  pair=PAIR, rate=150.0),
}
CASES = [(n, newton, mode) for n in (1, 2, 3) for newton in ("on", "off")
         for mode in ("straight", "restart", "data")]
# the spatial sort of atom_style grain at every third step (reneighbouring at every step):
# along the Hilbert curve (the default) and in LAMMPS' bins ("atom_style grain sort bins").
# Sorting permutes every per-atom array of the atom style and of the fixes (bond records,
# contact history, the fictitious stress, the splitter), so a wrong permutation shows here.
# "unsorted" (atom_modify sort 0 0) keeps the data file's random order, so that the
# reference's Hilbert sort at setup is a full permutation of the grains.
CASES += [(n, "on", mode) for n in (1, 2) for mode in ("hilbert", "bins", "unsorted")]
CASES += [(2, "off", "hilbert")]
# "resort": the first half in the data file's random order (atom_modify sort 0 0), the
# second with the Hilbert sort switched on, so that the second run's setup permutes every
# grain and the bond list without a neighbour build inside either run: what is kept per
# bond-list entry across runs (the bond loop's copy of the records) must follow
CASES += [(n, "on", "resort") for n in (1, 2)]
RESORT = "atom_modify sort 3 0.0\nneigh_modify every 1 delay 0 check no\n"
READ = READ_DATA + " extra/bond/per/atom 16 extra/special/per/atom 32"
FINAL = """write_dump all custom final.dump id x y z vx vy vz fx fy fz tqx tqy tqz modify sort id format float %.17g
write_data final.data nocoeff
"""


@pytest.fixture(scope="module")
def specimen(tmp_path_factory):
    d = tmp_path_factory.mktemp("consistency")
    run_voronoi(["--box", L, L, L, "--grains", 150, "--seed", 21, "--cleavage-scatter", 40,
                 "-o", "spec.data"], d)
    return d / "spec.data"


def head(newton, order=None):
    style = "atom_style grain" + (f" sort {order}" if order else "")
    return f"""units si
{style}
atom_modify map array
boundary s s s
comm_modify vel yes cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
newton {newton} {newton}
"""


def setup_commands(scene):
    s = SCENES[scene]
    return s["bond"] + "\n" + s["pair"] + s["fixes"] + f"""fix nve all nve/grain
compute frac all rbsn/fracture
timestep {DT}
"""


def thermo(scene):
    split = " f_split[1] f_split[2]" if scene == "split" else ""
    return f"thermo_style custom step atoms bonds c_frac[3] c_frac[4]{split}\nthermo {STEPS}\n"


def first_part(scene, newton, mode, data):
    r = SCENES[scene]["rate"]
    c = L / 2
    sorting = mode in ("hilbert", "bins", "unsorted")
    extra = {"hilbert": RESORT, "bins": RESORT, "unsorted": "atom_modify sort 0 0.0\n",
             "resort": "atom_modify sort 0 0.0\n"}
    start = head(newton, mode if mode in ("hilbert", "bins") else None) + \
        READ.format(file=str(data)) + "\nbond_style rbsn/aniso\n" + setup_commands(scene) + \
        extra.get(mode, "")
    start += f"""variable vx atom {r}*(x-{c})+{0.3 * r}*(y-{c})
variable vy atom {-0.5 * r}*(y-{c})+{0.2 * r}*(z-{c})
variable vz atom {0.4 * r}*(z-{c})-{0.25 * r}*(x-{c})
velocity all set v_vx v_vy v_vz units box
compute gdt all grain/timestep
""" + thermo(scene).replace("thermo_style custom step", "thermo_style custom step c_gdt") + \
        f"run {STEPS}\n" + thermo(scene)
    if mode == "straight" or sorting:
        return start + f"run {STEPS}\n" + FINAL
    if mode == "resort":
        return start + f"atom_modify sort 1000 0.0\nrun {STEPS}\n" + FINAL
    if mode == "restart":
        return start + "write_restart mid.restart\n"
    return start + "write_data mid.data nocoeff\n"


def second_part(scene, newton, mode):
    if mode == "restart":
        return ("read_restart mid.restart\ncomm_modify vel yes cutoff 0.02\n" + setup_commands(scene) +
                thermo(scene) + f"run {STEPS}\n" + FINAL)
    return (head(newton) + "bond_style rbsn/aniso\n" + READ.format(file="mid.data") +
            f"\nreset_timestep {STEPS}\n" + setup_commands(scene) + thermo(scene) + f"run {STEPS}\n" + FINAL)


def bond_pairs(path):
    _, sec = parse_data(path)
    return [tuple(sorted((int(b[2]), int(b[3])))) for b in sec.get("Bonds", [])]


_runs = {}


def run_case(specimen, tmp_path, scene, nprocs, newton, mode):
    key = (scene, nprocs, newton, mode)
    if key in _runs:
        return _runs[key]
    d = tmp_path / f"{scene}_{nprocs}_{newton}_{mode}"
    d.mkdir()
    res = run_lammps(first_part(scene, newton, mode, specimen), d, nprocs=nprocs)
    assert res.returncode == 0, res.output[-3000:]
    log = res.log
    if mode in ("restart", "data"):
        res = run_lammps(second_part(scene, newton, mode), d, nprocs=nprocs, name="in.second")
        assert res.returncode == 0, res.output[-3000:]
        log += res.log
    dump = np.loadtxt(d / "final.dump", skiprows=9)
    out = dict(log=log, dump=dump, pairs=bond_pairs(d / "final.data"),
               thermo=thermo_rows(res.log), first=thermo_rows(log.split("write_")[0]))
    _runs[key] = out
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("matrix")


@pytest.mark.parametrize("nprocs,newton,mode", CASES)
@pytest.mark.parametrize("scene", list(SCENES))
def test_matrix(specimen, workdir, scene, nprocs, newton, mode):
    ref = run_case(specimen, workdir, scene, 1, "on", "straight")
    got = run_case(specimen, workdir, scene, nprocs, newton, mode)
    n0 = len(parse_data(specimen)[1]["Atoms"])
    nb0 = len(bond_pairs(specimen))
    # the time step is stable (below half the estimate of compute grain/timestep)
    assert DT < 0.5 * ref["first"][0][0], ref["first"][0]
    for r in (ref, got):
        last = r["thermo"][2 * STEPS]
        atoms, bonds = int(last[0]), int(last[1])
        # no lost grain; every bond once; splits add bonds, nothing else removes one
        assert atoms == len(r["dump"])
        assert len(r["pairs"]) == bonds == len(set(r["pairs"]))
        if scene != "split":
            assert atoms == n0 and bonds == nb0
        else:
            assert atoms > n0 and bonds > nb0
    a, b = ref["dump"], got["dump"]
    lr, lg = ref["thermo"][2 * STEPS], got["thermo"][2 * STEPS]
    if scene in ("elastic", "fictitious", "symmetric", "slivers"):
        np.testing.assert_array_equal(a[:, 0], b[:, 0])
        for name, cols in (("velocity", slice(4, 7)), ("force", slice(7, 10)),
                           ("torque", slice(10, 13))):
            scale = np.abs(a[:, cols]).max()
            diff = np.abs(a[:, cols] - b[:, cols]).max() / scale
            print(f"MATRIX {scene} {nprocs} {newton} {mode} {name} {diff:.3e}")
            assert diff <= 1e-10, (name, diff)
        return
    # fracture statistics
    broken_ref, broken = lr[2], lg[2]
    print(f"MATRIX {scene} {nprocs} {newton} {mode} broken {broken:g} {broken_ref:g} "
          f"atoms {lg[0]:g} {lr[0]:g} bonds {lg[1]:g} {lr[1]:g}")
    assert broken_ref > 10                       # the scene does fracture
    assert abs(broken - broken_ref) <= max(3, 0.05 * broken_ref), (broken, broken_ref)
    if scene == "split":
        splits_ref = lr[0] - n0
        splits = lg[0] - n0
        assert splits_ref >= 3                   # the scene does split
        assert abs(splits - splits_ref) <= max(2, 0.1 * splits_ref), (splits, splits_ref)


# ---------------------------------------------------------------------------
# a grain with 44 faces (a bond on each) travels through three ranks


def fibonacci_sphere(n, r):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5 ** 0.5) * k
    s = np.sqrt(1 - z * z)
    return r * np.column_stack([s * np.cos(phi), s * np.sin(phi), z])


MIGRATE = """units si
atom_style grain
atom_modify map array
boundary f f f
comm_modify cutoff 0.02
special_bonds lj 0 1 1 coul 0 1 1
newton {newton} {newton}
processors {grid}
""" + READ_DATA.format(file="big.data") + """
change_box all x final -0.03 0.03 y final -0.01 0.01 z final -0.01 0.01 units box
bond_style rbsn/aniso
bond_coeff * 60e9
fix fs all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3
fix nve all nve/grain
displace_atoms all move -0.015 0 0 units box
variable vx atom 3000+400*y
variable vy atom 300*z
velocity all set v_vx v_vy 0 units box
neighbor 0.0005 bin
neigh_modify every 1 delay 0 check yes
compute own all property/atom proc
timestep 4e-8
dump d all custom 50 own.dump id c_own
dump_modify d sort id
thermo_style custom step atoms bonds
run 250
# every grain jumps back across both cuts at once (LAMMPS' irregular communication)
displace_atoms all move -0.03 0 0 units box
run 50
write_dump all custom final.dump id x y z vx vy vz fx fy fz tqx tqy tqz modify sort id format float %.17g
"""


def test_a_grain_with_44_bonds_migrates_through_three_ranks(tmp_path):
    """The exchange buffer must hold the largest grain with all its bonds' records (47
    values per bond slot; without them in AtomVecGrain's maxexchange this run dies of heap
    corruption in the jump back): a grain with 44 faces, each a bond, carried by a rigid
    translation (3000 m/s, 250 steps, plus a shear) across both cuts of a 3 x 1 x 1
    processor grid, then every grain at once back across both cuts (displace_atoms),
    against the same run on 1 rank: every grain and bond kept, the same
    velocities, forces and torques to 1e-9 (measured: 4e-11, 1.4e-10, 2.5e-10).  The
    tolerance is looser than the matrix's 1e-10 because the round-off of a nucleus
    jump is that of the coordinates (up to 30 mm here), over 250 steps instead of 40."""
    seeds = np.vstack([[0.0, 0.0, 0.0], fibonacci_sphere(44, 0.0025),
                       fibonacci_sphere(120, 0.0058)])
    np.savetxt(tmp_path / "seeds.txt", seeds)
    run_voronoi(["--box", 0.016, 0.016, 0.016, "--seeds", "seeds.txt", "-o", "big.data"],
                tmp_path)
    h, sec = parse_data(tmp_path / "big.data")
    faces_of_1 = [f for f in sec["Faces"] if int(f[0]) == 1]
    bonds_of_1 = [b for b in sec["Bonds"] if "1" in (b[2], b[3])]
    assert len(faces_of_1) == 44 and len(bonds_of_1) == 44
    out = {}
    for n, grid, newton in ((1, "1 1 1", "on"), (3, "3 1 1", "on"), (3, "3 1 1", "off")):
        d = tmp_path / f"r{n}{newton}"
        d.mkdir()
        (d / "big.data").write_text((tmp_path / "big.data").read_text())
        res = run_lammps(MIGRATE.format(newton=newton, grid=grid), d, nprocs=n)
        assert res.returncode == 0, res.output[-3000:]
        last = thermo_rows(res.log)[300]
        assert int(last[0]) == len(seeds) and int(last[1]) == len(sec["Bonds"])
        out[(n, newton)] = np.loadtxt(d / "final.dump", skiprows=9)
        if n == 3:
            owners = [int(l.split()[1]) for l in (d / "own.dump").read_text().splitlines()
                      if l.startswith("1 ")]
            # steps 0, 50, ..., 250 on ranks 0 -> 1 -> 2; 300: jumped back and moved on to 1
            assert owners[0] == 0 and 1 in owners[1:5] and owners[5] == 2, owners
            assert len(owners) == 7 and owners[6] == 1, owners
    ref = out[(1, "on")]
    assert -0.01 < ref[0, 1] < 0.0      # grain 1 is on the middle rank's side again
    for key in ((3, "on"), (3, "off")):
        got = out[key]
        for name, cols in (("velocity", slice(4, 7)), ("force", slice(7, 10)),
                           ("torque", slice(10, 13))):
            # velocities about the mean (the translation is 3000 m/s)
            a = ref[:, cols] - ref[:, cols].mean(0)
            diff = np.abs(got[:, cols] - ref[:, cols]).max() / np.abs(a).max()
            print(key, name, diff)
            assert diff <= 1e-9, (key, name, diff)
