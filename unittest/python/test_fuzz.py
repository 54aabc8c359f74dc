"""The fuzzers of tools/fuzz, a few hundred cases each (the thousands: test_full_fuzz.py,
tools/ldem test --full).

Each fuzzer exits non-zero when a case crashes, hangs, ends with a non-zero status and no
error message, writes a data file with nan/inf, or (in the sanitizer build) makes a
sanitizer report; the cases that did are printed and kept."""
import os
import subprocess
import sys

import pytest

import ldemtest

FUZZ = os.path.join(ldemtest.ROOT, "tools", "fuzz")
BUILD = os.environ.get("LDEM_BUILD", os.path.dirname(ldemtest.LMP))


def fuzz(tool, cases, seed, out):
    res = subprocess.run([sys.executable, os.path.join(FUZZ, tool), "--build", BUILD,
                          "--cases", str(cases), "--seed", str(seed), "--out", str(out)],
                         capture_output=True, text=True, timeout=3600)
    print(res.stdout[-3000:], res.stderr[-3000:])
    assert res.returncode == 0, res.stdout[-5000:] + res.stderr[-3000:]
    return res.stdout


@pytest.mark.parametrize("tool,cases", [("fuzz_data.py", 100), ("fuzz_restart.py", 80),
                                        ("fuzz_voronoi.py", 150)])
def test_fuzzer_finds_nothing(tool, cases, tmp_path):
    out = fuzz(tool, cases, 101, tmp_path)
    # the cases did run: most mutated inputs are rejected with a message
    assert '"error": ' in out and '"finding": 0' in out, out
