"""Elastic waves (examples/waves): a plane pulse in a periodic Asan gneiss block runs at
the Christoffel speed of its mode, for qP, qSV and SH, across the isotropy plane, along
it and at 45 degrees, with the energy-conserving fictitious stress; the same on 2 ranks.

The block is 128 x 6 x 6 grain sizes (4608 grains), the pulse 4 grain sizes wide (the
spectrum's weight lies at wavelengths of 20-60 grain sizes), so the lattice's dispersion
is below 1 % (doc/validation.md 6): the acceptance is 3 %.  A model whose static TI
stiffness were wrong by 6 % in the relevant modulus would fail it."""
import os
import sys

import numpy as np
import pytest

from ldemtest import LMP, ROOT, VORONOI

sys.path.insert(0, os.path.join(ROOT, "examples", "waves"))
import waves  # noqa: E402

D = 1e-3


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    d = tmp_path_factory.mktemp("waves")
    data, L = waves.make_specimen(VORONOI, d, D, 128, 6, seed=2)
    return d, data, L


def test_christoffel_reference():
    """The reference itself: across the plane qP = sqrt(C11/rho) with C11 along the
    normal, SH = qSV = sqrt(G12/rho); along the plane SH = sqrt(G23/rho)."""
    m = waves.ASAN
    E1, E2, nu12, nu23 = m["E1"], m["E2"], m["nu12"], m["nu23"]
    nu21 = nu12 * E2 / E1
    C11 = E1 * (1 - nu23) / (1 - nu23 - 2 * nu12 * nu21)    # along the normal
    m0 = waves.christoffel(m, 0.0)
    assert m0["qP"][0] == pytest.approx(np.sqrt(C11 / waves.RHO), rel=1e-12)
    assert m0["SH"][0] == pytest.approx(np.sqrt(m["G12"] / waves.RHO), rel=1e-12)
    m90 = waves.christoffel(m, 90.0)
    assert m90["SH"][0] == pytest.approx(np.sqrt(E2 / (2 * (1 + nu23)) / waves.RHO), rel=1e-12)
    assert m90["qSV"][0] == pytest.approx(np.sqrt(m["G12"] / waves.RHO), rel=1e-12)
    # the example's own TI stiffness (it stands alone) is the tests' one
    from test_fictitious import ti_stiffness
    a = np.array([0.3, -0.5, 0.8])
    assert np.allclose(waves.ti_stiffness(**m, a=a), ti_stiffness(**m, a=a), rtol=1e-14,
                       atol=1e-14 * m["E2"])
    # at 45 degrees the qP polarization leaves the propagation direction
    p = waves.christoffel(m, 45.0)["qP"][1]
    assert 0.5 < abs(p[0]) < 0.999 and abs(p[1]) < 1e-12


@pytest.mark.parametrize("phi", [0.0, 45.0, 90.0])
def test_wave_speeds(block, phi):
    """qP, qSV and SH within 3 % of the Christoffel speed; the pulse is plane (six gauges
    on one straight line in x-t within 0.1 grain size); the energy changes by less than
    1e-3 over the run (undamped, force symmetric)."""
    d, data, L = block
    E_R = waves.ti_lambda_min(waves.ASAN)
    for mode in ("qP", "qSV", "SH"):
        r = waves.run_mode(LMP, d, data, L, D, waves.ASAN, phi, mode, E_R, "symmetric", 4.0)
        de = waves.energy_change(r)
        print(f"phi {phi:g} {mode}: {r['c']:.1f} m/s, Christoffel {r['c_th']:.1f}, "
              f"error {100 * r['err']:+.2f} %, fit residual {r['resid'] / D:.3f} d, "
              f"energy change {de:.1e}, {r['steps']} steps, {r['wall']:.1f} s")
        assert abs(r["err"]) < 0.03, (phi, mode, r["err"])
        assert r["resid"] < 0.1 * D
        assert de < 1e-3
        # the pulse arrived: the last gauge saw at least 40 % of half the initial amplitude
        assert np.abs(r["S"][:, 5]).max() > 0.4 * 0.5 * 0.01


def test_two_ranks(block):
    """2 ranks (bonds across ranks and across the periodic boundary): the same gauge
    signals to round-off, hence the same speed."""
    d, data, L = block
    E_R = waves.ti_lambda_min(waves.ASAN)
    r1 = waves.run_mode(LMP, d, data, L, D, waves.ASAN, 45.0, "qSV", E_R, "symmetric", 4.0,
                        tag="np1")
    r2 = waves.run_mode(LMP, d, data, L, D, waves.ASAN, 45.0, "qSV", E_R, "symmetric", 4.0,
                        nprocs=2, tag="np2")
    assert r1["S"].shape == r2["S"].shape
    assert np.abs(r2["S"] - r1["S"]).max() < 1e-8 * np.abs(r1["S"]).max()
    assert r2["c"] == pytest.approx(r1["c"], rel=1e-8)


def test_standing_waves_dispersion(block):
    """Standing waves of wavelengths L/m (m = 1 ... 12, 128 ... 10.7 grain sizes) of the qP
    mode along the isotropy plane: the phase speed tends to Christoffel's as the
    wavelength grows (within 0.2 % at 128 and 64 grain sizes), falls monotonically with
    the wave number, by about (k d)^2 (the 64-grain-size deficit is 3-5x the 128 one), and
    is within 3 % down to 12.8 grain sizes (measured: 2.1 %; 3.0 % at 10.7)."""
    d, data, L = block
    E_R = waves.ti_lambda_min(waves.ASAN)
    r = waves.run_modes(LMP, d, data, L, D, waves.ASAN, 90.0, "qP", E_R, "symmetric")
    ratio = np.array([q["ratio"] for q in r["modes"]])
    print("phase speed / Christoffel at L/m:", " ".join(f"{v:.4f}" for v in ratio))
    assert all(q["resid"] < 0.02 for q in r["modes"])
    assert abs(ratio[0] - 1) < 2e-3 and abs(ratio[1] - 1) < 2e-3
    assert np.all(np.diff(ratio) < 0)
    assert 3 < (1 - ratio[1]) / (1 - ratio[0]) < 5
    assert ratio[9] > 0.97    # L/10 = 12.8 grain sizes
