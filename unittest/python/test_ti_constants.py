"""Virtual laboratory tests of fix fictitious-stress: the five transversely isotropic
constants, fitted to the compliance measured in quasi-static uniaxial tests on 2000-grain
Voronoi boxes, within 3 % (mean of 3 seeds) at isotropy-plane orientations 0, 30, 60 and
90 degrees, for the paper's point-load material (E2/E1 = 2.33).
"""
import numpy as np

import tilab
from test_fictitious import PL
from test_ti_lab import axis_at, specimen


def measured_constants(d, data, mat, theta, E_R, tag):
    """Fit the five constants to the compliance columns of uniaxial tests along x, y, z
    of the specimen with its isotropy-plane normal at theta from z (in the x-z plane),
    plus an off-axis test (normal at theta + 45) that resolves G12 at 0 and 90 degrees."""
    cols = {}
    for load in (0, 1, 2):
        s, eps, _ = tilab.uniaxial(d, data, mat, axis_at(theta), E_R, load=load,
                                   tag=f"{tag}l{load}")
        cols[(theta, load)] = tilab.voigt(eps) / s
    s, eps, _ = tilab.uniaxial(d, data, mat, axis_at(theta + 45), E_R, load=2, tag=f"{tag}off")
    cols[(theta + 45, 2)] = tilab.voigt(eps) / s

    from scipy.optimize import least_squares

    def resid(p):
        m = dict(E1=p[0] * 1e9, E2=p[1] * 1e9, G12=p[2] * 1e9, nu12=p[3], nu23=p[4])
        out = []
        for (th, load), col in cols.items():
            S = tilab.compliance_lab(m, axis_at(th))
            out.extend((S[:, load] - col) / abs(S[load, load]))
        return out

    p = least_squares(resid, [mat["E1"] / 1e9, mat["E2"] / 1e9, mat["G12"] / 1e9,
                              mat["nu12"], mat["nu23"]]).x
    return dict(E1=p[0] * 1e9, E2=p[1] * 1e9, G12=p[2] * 1e9, nu12=p[3], nu23=p[4])


def test_five_constants(tmp_path_factory):
    mat = PL
    E_R = 0.5 * (mat["E1"] + mat["E2"])
    specimens = [specimen(tmp_path_factory, seed) for seed in (1, 2, 3)]
    worst = 0.0
    for theta in (0, 30, 60, 90):
        fits = [measured_constants(d, data, mat, theta, E_R, f"t{theta}") for d, data in specimens]
        for key in ("E1", "E2", "G12", "nu12", "nu23"):
            mean = np.mean([f[key] for f in fits])
            err = mean / mat[key] - 1
            print(f"theta {theta:2d}: {key:4s} mean of 3 seeds {mean:.5g} "
                  f"(target {mat[key]:.5g}, error {err:+.4f}; seeds "
                  + ", ".join(f"{f[key] / mat[key] - 1:+.4f}" for f in fits) + ")")
            worst = max(worst, abs(err))
    assert worst < 0.03, worst


