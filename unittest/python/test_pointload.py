"""The point-load comparison against CalculiX runs end to end (tools/pointload): 2500
grains, isotropy plane vertical, FEM 20^3 C3D8I loaded, like the GBM, through the loaded
grain as one rigid body.  The full study (3 orientations x 3 resolutions) is
`tools/ldem pointload`; its results are in doc/validation.md."""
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
    fem = pointload.run_fem(str(tmp_path / "fem"), 0.0, 20, rigid=gbm["rigid"])
    err, err_far, npts, err_avg = pointload.compare(gbm, fem, 0.0, str(tmp_path / "pl.png"))
    print(f"point load, 2500 grains, theta 0: relative L2 error {err:.4f} "
          f"(FEM averaged over the grains {err_avg:.4f}, beyond 20 mm {err_far:.4f}), "
          f"{npts} grains compared")
    assert npts > 100
    assert err < 0.10 and err_avg < 0.10
    assert os.path.getsize(tmp_path / "pl.png") > 10000
