#!/usr/bin/python3
"""Energy behaviour of the fictitious-stress facet-force forms in undamped explicit dynamics
(doc/fictitious_stress.md 2): 1000-grain box, random velocities, 3000 steps at half the
estimated critical step, no damping; prints the total energy (ke + ebond) at the end over
its value at step 100 for each form and material. A ratio near 1 is energy-stable; the
averaged form grows because its stiffness is not symmetric.
Environment as for the tests; not a test. Usage: fictitious_energy.py [form ...]
"""
import pathlib
import sys
import tempfile

here = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(here.parent.parent / "unittest" / "python"))
import test_ti_extreme  # noqa: E402
from ldemtest import run_voronoi  # noqa: E402

forms = sys.argv[1:] or ["average", "compact", "lever"]
work = pathlib.Path(tempfile.mkdtemp(prefix="ldem_energy_"))
run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", 1000, "--seed", 5, "--quiet",
             "-o", "box.data"], work)
ASAN = dict(E1=54.4e9, E2=68.3e9, G12=17.1e9, nu12=0.2, nu23=0.3)
STRONG = dict(E1=10e9, E2=100e9, G12=8e9, nu12=0.1, nu23=0.3)
cases = [("Asan gneiss", ASAN, "(E1+E2)/2", 0.5 * (ASAN["E1"] + ASAN["E2"])),
         ("Asan gneiss", ASAN, "E2", ASAN["E2"]),
         ("E1 = 10, E2 = 100 GPa", STRONG, "(E1+E2)/2", 0.5 * (STRONG["E1"] + STRONG["E2"])),
         ("E1 = 10, E2 = 100 GPa", STRONG, "E2", STRONG["E2"])]
print("| material | E_R | " + " | ".join(forms) + " |")
print("|---|---|" + "---|" * len(forms))
for name, mat, ername, E_R in cases:
    ratios = []
    for form in forms:
        res, rows = test_ti_extreme.dynamic_run(work, work / "box.data", mat, E_R, 0.0, 0.5,
                                                force=form)
        e = rows[:, 3]
        ratios.append(f"{e[-1] / e[1]:.3g}" if res.returncode == 0 and len(e) > 2 else "failed")
    print(f"| {name} | {ername} | " + " | ".join(ratios) + " |", flush=True)
