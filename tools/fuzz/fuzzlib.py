"""What the LDEM fuzzers share: running one case and judging it, and the summary.

A case passes when the program ends normally, or stops with its own error message (a
LAMMPS "ERROR" line, or the pre-processor's "ldem-voronoi: ERROR"), with a non-zero
status, within the time limit. Anything else is a finding: a signal (segmentation fault,
abort, an uncaught exception), a non-zero status without a message, a hang, or a report
from AddressSanitizer / UndefinedBehaviorSanitizer (when the programs are a sanitizer
build, tools/ldem test --sanitize, whose reports go to files under $ASAN_OPTIONS'
log_path: a report file that appears during the case is a finding too).

Where a crash or hang happened is read off the stack: Open MPI's signal handler prints it
for a crash, gdb (when installed) takes it from a hung process before it is killed, a
sanitizer report holds it.  A stack with no LDEM frame that runs through LAMMPS' own
ReadRestart::command is counted apart, as 'upstream': LAMMPS' restart reader uses the
record lengths and coordinates of the per-atom section (to skip records and to remap
atoms into the box) before it hands a record to the atom style, so a damaged length or a
coordinate of 1e300 crashes or hangs it for every atom style; LDEM cannot guard code that
runs before any of its own.  (Under AddressSanitizer the same reader also shows a read past
a buffer in ReadRestart::check_eof_magic() on a damaged end of file.)  A case's sanitizer
report is moved out of the report directory into the case's findings (OUT/findings/*.out),
so that the sanitizer run's own check sees only reports the fuzzers did not judge.
"""
import argparse
import glob
import json
import os
import re
import subprocess
import time


def arguments(doc, cases, out, timeout):
    """The command line every fuzzer takes; returns (args, build, out, work) with the
    directories absolute and OUT/work created."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--build", default="build", help="the build directory (lmp, ldem-voronoi)")
    ap.add_argument("--cases", type=int, default=cases)
    ap.add_argument("--out", default=out)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=timeout, help="seconds per case")
    args = ap.parse_args()
    build = os.path.abspath(args.build)
    outdir = os.path.abspath(args.out)
    work = os.path.join(outdir, "work")
    os.makedirs(work, exist_ok=True)
    return args, build, outdir, work


def sanitizer_reports(pid):
    """The sanitizer report files of process pid (log_path.PID; none without a sanitizer
    build): reports of other processes running at the same time are theirs."""
    files = set()
    for var in ("ASAN_OPTIONS", "UBSAN_OPTIONS"):
        m = re.search(r"log_path=([^:]+)", os.environ.get(var, ""))
        if m:
            files.update(glob.glob(f"{m.group(1)}.{pid}"))
    return files


LDEM_FRAMES = re.compile(r"AtomVecGrain|BondRBSNAniso|FixFictitiousStress|FixCleavageSplit|"
                         r"FixNVEGrain|FixGrainData|FixPointLoad|ComputeGrain|ComputeRBSN|"
                         r"DumpGrain|LDEM")
UPSTREAM_FRAMES = re.compile(r"ReadRestart::command|ReadRestart7command")


def stack_of_hung(pid):
    """The stack of a hung process, from gdb (empty without gdb)."""
    try:
        res = subprocess.run(["gdb", "-p", str(pid), "-batch", "-ex", "bt 30"],
                             capture_output=True, text=True, timeout=60, errors="replace")
        return "\n".join(l for l in res.stdout.splitlines() if l.startswith("#"))
    except (OSError, subprocess.TimeoutExpired):
        return ""


def where(output):
    """'upstream' for a crash or hang in LAMMPS' restart reader outside LDEM code, else
    'ldem' (an LDEM frame on the stack, or no stack to tell)."""
    if UPSTREAM_FRAMES.search(output) and not LDEM_FRAMES.search(output):
        return "upstream"
    return "ldem"


def run_case(cmd, cwd, timeout, message, env=None):
    """Run one case; returns (verdict, output) with verdict 'ok', 'error', 'upstream' or
    'finding'."""
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, errors="replace")
    try:
        output, _ = proc.communicate(timeout=timeout)
        if proc.returncode == 0:
            verdict = "ok"
        elif proc.returncode > 0 and message in output:
            verdict = "error"
        else:
            verdict = "finding"
            output = f"exit status {proc.returncode}\n" + output
    except subprocess.TimeoutExpired:
        stack = stack_of_hung(proc.pid)
        proc.kill()
        output, _ = proc.communicate()
        verdict = "finding"
        output = f"no end within {timeout} s (hang); stack:\n{stack}\n" + output
    new = sanitizer_reports(proc.pid)
    if new:
        # the report becomes part of the case (kept with its input by Tally.add), so that
        # the sanitizer run's own check counts what the fuzzer did not judge
        verdict = "finding"
        for f in sorted(new):
            with open(f, errors="replace") as fp:
                output += f"\nsanitizer report {f}:\n" + fp.read()
            os.remove(f)
    if verdict == "finding" and where(output) == "upstream":
        verdict = "upstream"
    return verdict, output


class Tally:
    """Counts by verdict and by mutation kind; findings with their input kept."""

    def __init__(self, out):
        self.out = out
        self.findings_dir = os.path.join(out, "findings")
        os.makedirs(self.findings_dir, exist_ok=True)
        self.tally = {"ok": 0, "error": 0, "upstream": 0, "finding": 0}
        self.kinds = {}
        self.findings = []
        self.t0 = time.time()

    def add(self, case, kind, verdict, output, save):
        """save(path) writes the case's input to path (called for findings only)."""
        self.tally[verdict] += 1
        k = self.kinds.setdefault(kind.split("+")[0],
                                  {"ok": 0, "error": 0, "upstream": 0, "finding": 0})
        k[verdict] += 1
        if verdict in ("finding", "upstream"):
            path = os.path.join(self.findings_dir, f"{verdict}{case}")
            save(path)
            with open(path + ".out", "w") as f:
                f.write(output)
            self.findings.append(dict(case=case, kind=kind, verdict=verdict, input=path,
                                      tail=output[-2500:]))

    def finish(self, **info):
        summary = dict(info, tally=self.tally, by_mutation=self.kinds, findings=self.findings,
                       seconds=round(time.time() - self.t0, 1))
        with open(os.path.join(self.out, "summary.json"), "w") as f:
            json.dump(summary, f, indent=1)
        print(json.dumps({k: summary[k] for k in ("cases", "tally", "seconds")}))
        for fd in [f for f in self.findings if f["verdict"] == "finding"][:20]:
            print("FINDING", fd["case"], fd["kind"], fd["input"],
                  fd["tail"][-600:].replace("\n", " | "))
        return 1 if self.tally["finding"] else 0
