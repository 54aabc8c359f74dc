#!/usr/bin/python3
"""Rerun the benchmarks and regenerate the tables of doc/performance.md (`tools/ldem bench`).

Every generated table of doc/performance.md sits between two markers,

    <!-- bench:NAME -->
    ...
    <!-- /bench:NAME -->

and is the standard output of one benchmark script (PARTS below), preceded by a line that
says when, on what machine, at what load and with which command it was measured.  This
script runs the parts asked for (default: all), keeps each output in OUT/NAME.md and
replaces the block of that name in the document.  The prose around a block is not
touched: read a regenerated table against the prose with its date in mind (git diff shows
what moved).  The pre-processor's page, doc/voronoi_performance.md, is regenerated as a
whole by its own part (`voronoi`).

    bench/run.py --build build                  # every part (about 1.5 hours on 2 cores, estimated)
    bench/run.py --build build rbsn fictitious  # some parts
    bench/run.py --list
"""
import argparse
import os
import platform
import re
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "doc", "performance.md")
PY = sys.executable

# name: (script relative to bench/, its arguments, about how long it takes here)
PARTS = {
    "rbsn": ("rbsn/rbsn_vs_bpm.py", ["--grains", "10000", "--steps", "1000", "--repeat", "3"], "5 min"),
    "fictitious": ("rbsn/fictitious_overhead.py", ["--grains", "10000", "--steps", "1000"], "5 min"),
    "fracture": ("rbsn/fracture_overhead.py", ["--grains", "10000", "--steps", "500", "--repeat", "3"], "3 min"),
    "split": ("rbsn/split_overhead.py", ["--grains", "10000", "--steps", "1000", "--repeat", "3"], "8 min"),
    "scale": ("scale/scale.py", ["--sizes", "1000", "10000", "100000", "1000000", "--ranks", "1", "2",
                                 "--steps", "100", "--features", "100000", "--orders", "bins"],
              "40 min"),
    "balance": ("scale/balance.py", ["--grains", "20000", "--steps", "300", "--repeat", "3"], "4 min"),
    "stability": ("rbsn/stability.py", [], "10 min"),
    "alpha": ("rbsn/alpha_table.py", [], "3 min, measured"),
    "ucs": ("ucs/ucs_timestep.py", [], "15 min"),
    "voronoi": ("voronoi/run.py", [], "5 min"),
}


def machine():
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = int(open("/proc/meminfo").readline().split()[1]) / 2**20
    return f"{model}, {os.cpu_count()} cores, {mem:.0f} GiB, {platform.system()} {platform.release()}"


def replace_block(text, name, body):
    pat = re.compile(rf"(<!-- bench:{re.escape(name)} -->\n).*?(<!-- /bench:{re.escape(name)} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"doc/performance.md has no block <!-- bench:{name} -->")
    return pat.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("parts", nargs="*", help="default: all")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=None, help="outputs (default: BUILD/bench)")
    ap.add_argument("--no-doc", action="store_true", help="do not touch doc/performance.md")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args()
    if args.list:
        for k, (script, a, t) in PARTS.items():
            print(f"{k:12s} bench/{script} {' '.join(a)}   (about {t})")
        return 0
    parts = args.parts or list(PARTS)
    for p in parts:
        if p not in PARTS:
            raise SystemExit(f"unknown part '{p}' (bench/run.py --list)")
    build = os.path.abspath(args.build)
    out = os.path.abspath(args.out or os.path.join(build, "bench"))
    os.makedirs(out, exist_ok=True)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               LD_LIBRARY_PATH=build, LDEM_LMP=os.path.join(build, "lmp"),
               LDEM_VORONOI=os.path.join(build, "ldem-voronoi"), LDEM_ROOT=ROOT, LDEM_BUILD=build)
    for p in parts:
        script, a, _ = PARTS[p]
        cmd = [PY, os.path.join(ROOT, "bench", script)]
        if p == "voronoi":
            cmd += [os.path.join(build, "ldem-voronoi")]
        elif p not in ("stability", "alpha"):
            cmd += ["--build", build]
        if p == "scale":
            cmd += ["--out", out]
        cmd += a
        load = open("/proc/loadavg").read().split()[0]
        stamp = time.strftime("%Y-%m-%d %H:%M")
        print(f"[bench {time.strftime('%H:%M:%S')}] {p}: {' '.join(cmd)}", flush=True)
        t0 = time.time()
        run = subprocess.run(cmd, cwd=out, env=env, capture_output=True, text=True)
        if run.returncode:
            raise SystemExit(f"{p} failed:\n{run.stdout[-3000:]}{run.stderr[-3000:]}")
        shown = f"bench/{script} {' '.join(a)}".strip()
        head = (f"*Measured {stamp} by `tools/ldem bench {p}` (`{shown}`, {time.time() - t0:.0f} s) "
                f"on {machine()}; load average {load} at the start.*\n\n")
        body = head + run.stdout
        with open(os.path.join(out, f"{p}.md"), "w") as f:
            f.write(body + "\n")
        print(body, flush=True)
        if not args.no_doc and p != "voronoi":
            text = open(DOC).read()
            with open(DOC, "w") as f:
                f.write(replace_block(text, p, body))
    return 0


if __name__ == "__main__":
    sys.exit(main())
