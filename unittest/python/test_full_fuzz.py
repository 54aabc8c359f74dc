"""The long fuzzing campaign (tools/ldem test --full): a few thousand cases per fuzzer,
three seeds each; the counts of doc/reliability.md section 2 come from these runs."""
import pytest

from test_fuzz import fuzz


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("tool,cases", [("fuzz_data.py", 700), ("fuzz_restart.py", 700),
                                        ("fuzz_voronoi.py", 700)])
def test_fuzz_campaign(tool, cases, seed, tmp_path):
    out = fuzz(tool, cases, seed, tmp_path)
    assert '"finding": 0' in out, out
