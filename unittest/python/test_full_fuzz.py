"""The long fuzzing campaign (tools/ldem test --full): 3200 cases in all, two seeds per
fuzzer (about 45 minutes on one core); doc/reliability.md section 2 gives the counts."""
import pytest

from test_fuzz import fuzz


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("tool,cases", [("fuzz_data.py", 600), ("fuzz_restart.py", 400),
                                        ("fuzz_voronoi.py", 600)])
def test_fuzz_campaign(tool, cases, seed, tmp_path):
    out = fuzz(tool, cases, seed, tmp_path)
    assert '"finding": 0' in out, out
