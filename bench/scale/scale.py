#!/usr/bin/python3
"""Benchmark: the whole chain from pre-processor to a running model, against the number
of grains (bench/scale).  For each size N (a box of N Voronoi grains of the same mean size,
0.05 m per 1000 grains, seed 1, the default 10 Lloyd iterations):

* ldem-voronoi: wall time and peak resident memory (/usr/bin/time), data file size;
* LAMMPS on 1 and 2 ranks (--ranks): read_data time, the memory LAMMPS reports per rank
  and the peak resident memory of each rank, then STEPS steps of Asan gneiss with
  fix fictitious-stress (undamped, a small random velocity field) with LAMMPS' timing
  breakdown (Bond, Modify, Comm, Neigh, Other);
* with --features N: at size N, one rank, the cost of each feature on its own (plain
  springs; fictitious stress; breakable bonds with facet contacts; pair contacts; the
  cleavage-split check);
* with --orders: at every size, one rank, the same run with the grains in other memory
  orders ("bins": LAMMPS' row-major sort bins, atom_style grain sort bins; "unsorted":
  atom_modify sort 0 0, the data file's order), next to the default Hilbert order.

Prints Markdown tables (the ones in doc/performance.md, "Scale") and writes them with all
numbers to OUT/scale.json.  Not a test: it asserts nothing.

    bench/scale/scale.py --build build --sizes 1000 10000 100000 1000000 --steps 100
    bench/scale/scale.py --build build --sizes 50000 100000 --ranks 1 2   # strong/weak scaling
"""
import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "rbsn"))
import benchkit  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
ap.add_argument("--build", default="build")
ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
ap.add_argument("--steps", type=int, default=100)
ap.add_argument("--lloyd", type=int, default=10)
ap.add_argument("--features", type=int, default=0, metavar="N",
                help="also time each feature on its own at N grains (1 rank)")
ap.add_argument("--orders", nargs="*", default=[], choices=["bins", "unsorted"],
                help="also run each size on 1 rank in these memory orders")
ap.add_argument("--work", default=None, help="directory for the data files (default: a temporary one)")
ap.add_argument("--out", default="bench_scale_out")
ap.add_argument("--keep", action="store_true", help="keep the data files")
args = ap.parse_args()
build = os.path.abspath(args.build)
os.makedirs(args.out, exist_ok=True)
work = args.work or tempfile.mkdtemp(prefix="ldem_scale_")
os.makedirs(work, exist_ok=True)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           LD_LIBRARY_PATH=build)

TIMES = os.path.join(work, "times.txt")
# wall (s), peak RSS (kB) of every process (each MPI rank appends its own line)
TIME = ["/usr/bin/time", "-a", "-o", TIMES, "-f", "%e %M"]


def timed(cmd, cwd):
    """Run cmd under /usr/bin/time; returns (stdout+stderr, [(wall, rss_MB) per process])."""
    if os.path.exists(TIMES):
        os.remove(TIMES)
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL)
    text = p.stdout + p.stderr
    if p.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{text[-3000:]}")
    with open(TIMES) as f:
        t = [(float(w), int(k) / 1024) for w, k in re.findall(r"^(\S+) (\d+)$", f.read(), re.M)]
    if not t:
        raise RuntimeError(f"no /usr/bin/time report in {TIMES}")
    return text, t


def specimen(n):
    L = benchkit.edge(n)
    data = os.path.join(work, f"box{n}.data")
    text, t = timed(TIME + [f"{build}/ldem-voronoi", "--box", *[f"{L:.6g}"] * 3, "--grains",
                            str(n), "--seed", "1", "--lloyd", str(args.lloyd), "--threads", "0",
                            "-o", data], work)
    nb = int(re.search(r"(\d+) bonds", open(data).read(4096)).group(1))
    return dict(grains=n, L=L, bonds=nb, voronoi_s=t[0][0], voronoi_MB=t[0][1],
                file_MB=os.path.getsize(data) / 2**20), data


# Asan gneiss (Table 1 of Park et al.); the fictitious stress on or off, breakable bonds on
# or off, LAMMPS' granular pair style on or off
def script(data, L, fictitious=True, fracture=False, pair=False, split=False, order="hilbert"):
    style = "atom_style grain sort bins" if order == "bins" else "atom_style grain"
    sort = "atom_modify sort 0 0.0\n" if order == "unsorted" else ""
    s = f"""units si
{style}
{sort}atom_modify map array
boundary s s s
comm_modify vel yes cutoff {min(0.03, 0.4 * L):.6g}
special_bonds lj 0 1 1 coul 0 1 1
newton on on
read_data {data} fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
"""
    s += "bond_style rbsn/aniso\n"
    s += ("bond_coeff * 68.3e9 sigma_t 14.5e6 c 59.8e6 phi 21.9 kc 1.5e9 phi_r 18\n" if fracture
          else "bond_coeff * 68.3e9\n")
    if fictitious:
        s += "fix tiso all fictitious-stress 54.4e9 68.3e9 17.1e9 0.2 0.3\n"
    if split:
        # the cleavage check every 50 steps (the UCS example's strengths; nothing splits
        # under the small random velocities)
        s += "fix split all cleavage-split 6.9e6 57.6e6 0.0 every 50\n"
    if pair:
        s += ("pair_style granular\npair_coeff * * hooke 1.5e9 0.0 tangential linear_history "
              "1.5e9 0.0 0.32 damping viscoelastic\nneighbor 0.0005 bin\n"
              "neigh_modify every 10 delay 0 check yes\n")
    s += f"""fix nve all nve/grain
velocity all create 1e-6 1 dist gaussian units box
compute dtc all grain/timestep
thermo_style custom step c_dtc
run 0 post no
timestep $(0.5*c_dtc)
thermo_style custom step ke
thermo {args.steps}
run {args.steps}
"""
    return s


def lammps(data, L, nprocs, **kw):
    tag = f"{os.path.basename(data)}_{nprocs}_{int(time.time() * 1e3) % 10**9}"
    with open(os.path.join(work, f"in.{tag}"), "w") as f:
        f.write(script(data, L, **kw))
    cmd = TIME + [f"{build}/lmp", "-in", f"in.{tag}", "-log", "none"]
    if nprocs > 1:
        cmd = ["mpirun", "-np", str(nprocs), "--oversubscribe"] + cmd
    t0 = time.time()
    text, t = timed(cmd, work)
    wall = time.time() - t0
    # the average over ranks (the "Other" row has only that column)
    row = lambda name: float(re.search(rf"^{name}\s*\|[^|]*\|\s*(\S+)\s*\|", text, re.M).group(1))
    loop = [float(x) for x in re.findall(r"^Loop time of (\S+)", text, re.M)][-1]
    mem = [float(x) for x in re.findall(r"memory allocation \(min/avg/max\) = \S+ \| (\S+) \|", text)]
    rd = float(re.search(r"read_data CPU = (\S+) seconds", text).group(1))
    slots = int(re.search(r"(\d+) = max bonds/atom", text).group(1))
    special = int(re.search(r"(\d+) = max # of special neighbors", text).group(1))
    return dict(nprocs=nprocs, wall_s=wall, read_data_s=rd, loop_s=loop, bond_slots=slots,
                special_slots=special,
                ms_per_step=1e3 * loop / args.steps, lammps_MB_per_rank=max(mem),
                rss_MB_per_rank=max(r for _, r in t), rss_MB_total=sum(r for _, r in t),
                **{k.lower() + "_s": row(k) for k in ("Pair", "Bond", "Modify", "Comm", "Neigh", "Other")})


machine = f"{platform.node()}, {os.cpu_count()} cores, " + \
    open("/proc/meminfo").readline().split()[1] + " kB memory"
load = open("/proc/loadavg").read().split()[0]
# progress and the raw numbers on stderr, the tables on stdout
print(f"bench/scale/scale.py, {time.strftime('%Y-%m-%d %H:%M')}, {machine}, load {load} at start",
      file=sys.stderr)
out = dict(date=time.strftime("%Y-%m-%d"), machine=machine, load_at_start=load,
           steps=args.steps, lloyd=args.lloyd, sizes=[], features=[])
for n in args.sizes:
    spec, data = specimen(n)
    spec["runs"] = [lammps(data, spec["L"], p) for p in args.ranks]
    spec["orders"] = {}
    for o in args.orders:
        spec["orders"][o] = lammps(data, spec["L"], 1, order=o)
    out["sizes"].append(spec)
    print(json.dumps(spec), file=sys.stderr, flush=True)
    if n == args.features:
        for name, kw in (("plain springs", dict(fictitious=False)),
                         ("fictitious stress", dict()),
                         ("fictitious + breakable bonds", dict(fracture=True)),
                         ("fictitious + breakable bonds + pair granular", dict(fracture=True, pair=True)),
                         ("fictitious + breakable bonds + cleavage-split every 50",
                          dict(fracture=True, split=True))):
            r = lammps(data, spec["L"], 1, **kw)
            r["scene"] = name
            out["features"].append(r)
            print(json.dumps(r), file=sys.stderr, flush=True)
    if not args.keep:
        os.remove(data)
    with open(os.path.join(args.out, "scale.json"), "w") as f:
        json.dump(out, f, indent=1)

# ---- tables -------------------------------------------------------------------------------
ref = {p: None for p in args.ranks}
for s in out["sizes"]:
    for r in s["runs"]:
        if s["grains"] == 10000 or ref[r["nprocs"]] is None:
            ref[r["nprocs"]] = (s["grains"], r["ms_per_step"] / s["grains"])
print("\n| grains | bonds | ldem-voronoi (s) | its peak RSS (MB) | data file (MB) | ranks | read_data (s) "
      "| LAMMPS MB/rank | peak RSS, all ranks (MB) | KB per grain | ms per step | us per grain-step "
      "| vs the 1e4 row | Bond / Modify / Comm share |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
for s in out["sizes"]:
    for r in s["runs"]:
        g, c = ref[r["nprocs"]]
        per = r["ms_per_step"] / s["grains"]
        share = " / ".join(f"{100 * r[k] / r['loop_s']:.0f} %" for k in ("bond_s", "modify_s", "comm_s"))
        print(f"| {s['grains']} | {s['bonds']} | {s['voronoi_s']:.1f} | {s['voronoi_MB']:.0f} | "
              f"{s['file_MB']:.0f} | {r['nprocs']} | {r['read_data_s']:.2f} | {r['lammps_MB_per_rank']:.0f} | "
              f"{r['rss_MB_total']:.0f} | {1024 * r['rss_MB_total'] / s['grains']:.1f} | "
              f"{r['ms_per_step']:.2f} | {1e3 * per * r['nprocs']:.2f} | {per / c:.2f} | {share} |")
if len(args.ranks) > 1 and 1 in args.ranks:
    print("\n| grains | ranks | ms per step | strong-scaling efficiency vs 1 rank |")
    print("|---:|---:|---:|---:|")
    for s in out["sizes"]:
        t1 = next(r["ms_per_step"] for r in s["runs"] if r["nprocs"] == 1)
        for r in s["runs"]:
            print(f"| {s['grains']} | {r['nprocs']} | {r['ms_per_step']:.2f} | "
                  f"{100 * t1 / (r['nprocs'] * r['ms_per_step']):.0f} % |")
if args.orders and 1 in args.ranks:
    print("\n| grains | memory order (1 rank) | ms per step | us per grain-step | vs the 1e4 row, same order |")
    print("|---:|---|---:|---:|---:|")
    oref = {}
    for o in ["hilbert"] + args.orders:
        for s in out["sizes"]:
            r = next(r for r in s["runs"] if r["nprocs"] == 1) if o == "hilbert" else s["orders"][o]
            if s["grains"] == 10000 or o not in oref:
                oref[o] = r["ms_per_step"] / s["grains"]
    for s in out["sizes"]:
        for o in ["hilbert"] + args.orders:
            r = next(r for r in s["runs"] if r["nprocs"] == 1) if o == "hilbert" else s["orders"][o]
            per = r["ms_per_step"] / s["grains"]
            name = {"hilbert": "Hilbert curve (default)", "bins": "LAMMPS row-major bins",
                    "unsorted": "unsorted (data file)"}[o]
            print(f"| {s['grains']} | {name} | {r['ms_per_step']:.2f} | {1e3 * per:.2f} | "
                  f"{per / oref[o]:.2f} |")
if out["features"]:
    base = out["features"][0]["ms_per_step"]
    print(f"\n| scene ({args.features} grains, 1 rank) | ms per step | vs plain springs | Bond (s) | Modify (s) | Pair + Neigh (s) |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in out["features"]:
        print(f"| {r['scene']} | {r['ms_per_step']:.2f} | {r['ms_per_step'] / base:.2f} | "
              f"{r['bond_s']:.2f} | {r['modify_s']:.2f} | {r['pair_s'] + r['neigh_s']:.2f} |")
