"""The point-load comparison against CalculiX runs end to end (tools/pointload): 2500
grains, isotropy plane vertical, the 1 kN load on the axis (fix point/load at the centre
of the top face) against a 20^3 C3D8I mesh loaded at its centre node.  The full study
(orientations, resolutions, seeds, graded specimens) is `tools/ldem pointload`; its results
are in doc/validation.md."""
import os
import shutil
import sys

import pytest

from ldemtest import ROOT

sys.path.insert(0, os.path.join(ROOT, "tools", "pointload"))


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (calculix-ccx) not installed")
def test_point_load_small(tmp_path):
    import pointload
    build = os.path.dirname(os.environ["LDEM_LMP"])
    gbm = pointload.run_gbm(build, str(tmp_path / "gbm"), 2500, 0.0)
    assert gbm["converged"] < 1e-6
    fem = pointload.run_fem(str(tmp_path / "fem"), 0.0, 20)
    r = pointload.compare(gbm, fem, 0.0, str(tmp_path / "pl.png"))
    print(f"point load on the axis, 2500 grains, theta 0: relative L2 error of sigma_3 "
          f"{r['err']:.4f} outside 2 grain sizes, {r['err_beyond_10mm']:.4f} beyond 10 mm, "
          f"{r['err_beyond_20mm']:.4f} beyond 20 mm; {r['points']} grains compared")
    assert r["points"] > 100
    # measured 2026-12-15: 0.099 and 0.057 (136 grains); a load off the axis, a wrong
    # stiffness or a missing fictitious stress each give tens of per cent
    assert r["err"] < 0.25 and r["err_beyond_20mm"] < 0.08
    assert os.path.getsize(tmp_path / "pl.png") > 10000


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (calculix-ccx) not installed")
def test_pad_load_small(tmp_path):
    """The same 1 kN on a 10 mm pad in both models (fix point/load radius 0.005; the FEM's
    consistent nodal loads of the same pressure), 2500 grains, theta 0."""
    import pointload
    build = os.path.dirname(os.environ["LDEM_LMP"])
    gbm = pointload.run_gbm(build, str(tmp_path / "gbm"), 2500, 0.0, load="pad")
    assert gbm["converged"] < 1e-6
    assert "a pad of radius 0.005" in open(tmp_path / "gbm" / "log.lammps").read()
    fem = pointload.run_fem(str(tmp_path / "fem"), 0.0, 20,
                            pad=pointload.pad_points(pointload.PAD, pointload.PAD_POINTS_FEM))
    r = pointload.compare(gbm, fem, 0.0)
    print(f"10 mm pad, 2500 grains, theta 0: relative L2 error of sigma_3 {r['err']:.4f} "
          f"outside 2 grain sizes, {r['err_beyond_20mm']:.4f} beyond 20 mm")
    # measured 2026-12-20: 0.062 and 0.030; the point-loaded GBM against the same pad FEM
    # is 0.148 and 0.091 (and 0.099, 0.057 against the node FEM), so a pad that is not
    # spread over its grains fails this
    assert r["err"] < 0.09 and r["err_beyond_20mm"] < 0.045
