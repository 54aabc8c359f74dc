#!/usr/bin/python3
"""Observed stability limit of fix nve/grain + rbsn/aniso against compute grain/timestep's
estimate: undamped runs of 3000 steps at dt = c x estimate for increasing c; a run is
unstable if its total energy grows more than 10x or LAMMPS stops (grains fly apart).
Environment as for the tests; not a test.
"""
import pathlib
import sys
import tempfile

import numpy as np

here = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(here.parent.parent / "unittest" / "python"))
import test_rbsn  # noqa: E402
from ldemtest import run_voronoi  # noqa: E402

work = pathlib.Path(tempfile.mkdtemp(prefix="ldem_stab_"))
print("| specimen (1000 grains) | stable up to | unstable at |")
print("|---|---|---|")
for spec, args in (("box, 10 Lloyd iterations", ["--box", 0.05, 0.05, 0.05, "--grains", 1000]),
                   ("box, no Lloyd relaxation", ["--box", 0.05, 0.05, 0.05, "--grains", 1000,
                                            "--lloyd", 0]),
                   ("cylinder 54 x 135 mm", ["--cylinder", 0.054, 0.135, "--grains", 1000])):
    run_voronoi(args + ["--seed", 3, "-o", "s.data"], work)
    last_ok = None
    for c in np.arange(1.0, 3.01, 0.1):
        rows, res = test_rbsn.energy_run(work, work / "s.data", c, 3000, every=100,
                                         expect_ok=False)
        e = rows[:, 4] if len(rows) else np.array([np.nan])
        bad = res.returncode != 0 or not np.all(np.isfinite(e)) or e[-1] > 10 * e[0]
        if bad:
            break
        last_ok = c
    print(f"| {spec} | {last_ok:.1f}x | {c:.1f}x |", flush=True)
