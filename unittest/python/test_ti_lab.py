"""Virtual laboratory tests of fix fictitious-stress on 2000-grain Voronoi boxes (quasi-static
uniaxial stress between frictionless platens; strain from a gauge fit in the middle half).

- apparent modulus against the loading angle beta follows the TI formula within 2 %
  (Asan gneiss, beta = 0 ... 90 in 15-degree steps);
- (test_ti_constants.py: the five constants from fitted compliances);
- E_R in {E1, E2, (E1+E2)/2} changes the apparent moduli by less than 1 %.
"""
import numpy as np
import pytest

import tilab
from ldemtest import run_voronoi
from test_fictitious import PL

GRAINS = 2000


def specimen(tmp_path_factory, seed):
    d = tmp_path_factory.mktemp(f"s{seed}")
    run_voronoi(["--box", 0.05, 0.05, 0.05, "--grains", GRAINS, "--seed", seed, "--quiet",
                 "-o", "box.data"], d)
    return d, d / "box.data"


def axis_at(deg):
    th = np.radians(deg)
    return (np.sin(th), 0.0, np.cos(th))


def test_apparent_modulus_against_angle(tmp_path_factory):
    d, data = specimen(tmp_path_factory, 1)
    mat = tilab.ASAN
    E_R = 0.5 * (mat["E1"] + mat["E2"])
    worst = 0.0
    for beta in range(0, 91, 15):
        axis = axis_at(beta)
        s, eps, _ = tilab.uniaxial(d, data, mat, axis, E_R, load=2, tag=f"b{beta}")
        E = s / eps[2, 2]
        Eth = 1.0 / tilab.compliance_lab(mat, axis)[2, 2]
        print(f"beta {beta:2d}: E = {E / 1e9:.3f} GPa, TI {Eth / 1e9:.3f} GPa, "
              f"error {E / Eth - 1:+.4f}")
        worst = max(worst, abs(E / Eth - 1))
    assert worst < 0.02, worst


def test_E_R_does_not_matter(tmp_path_factory):
    d, data = specimen(tmp_path_factory, 4)
    mat = PL
    res = {}
    for E_R in (mat["E1"], mat["E2"], 0.5 * (mat["E1"] + mat["E2"])):
        for beta in (0, 45, 90):
            s, eps, _ = tilab.uniaxial(d, data, mat, axis_at(beta), E_R, load=2,
                                       tag=f"r{int(E_R / 1e9)}b{beta}")
            res[(E_R, beta)] = s / eps[2, 2]
    for beta in (0, 45, 90):
        vals = np.array([res[(E_R, beta)] for E_R in (mat["E1"], mat["E2"],
                                                       0.5 * (mat["E1"] + mat["E2"]))])
        spread = (vals.max() - vals.min()) / vals.mean()
        print(f"beta {beta}: E_app = " + ", ".join(f"{v / 1e9:.3f}" for v in vals)
              + f" GPa for E_R = E1, E2, mean; spread {spread:.4f}")
        assert spread < 0.01, (beta, spread)
