"""ldem-voronoi on bad command lines: an error that names the problem, promptly (a hang
is a failure: each run has a 60 s limit), and no output file where there should be none."""
import subprocess

import pytest

from ldemtest import VORONOI

BAD = [
    (["--box", "1", "1e-9", "1", "--grains", "50"], "too thin"),
    (["--cylinder", "1", "1e-9", "--grains", "20"], "too thin"),
    (["--box", "1", "1", "1", "--grains", "50", "--cleavage-dip", "200",
      "--cleavage-dipdir", "0"], "--cleavage-dip must be between 0 and 90"),
    (["--box", "1", "1", "1", "--grains", "50", "--cleavage-dip", "30",
      "--cleavage-dipdir", "400"], "--cleavage-dipdir must be between 0 and 360"),
    (["--box", "1", "1", "1", "--grains", "50", "--cleavage-angle", "400"],
     "--cleavage-angle must be between 0 and 180"),
    (["--box", "1", "1", "1", "--grains", "50", "--cleavage-angle", "-30"],
     "--cleavage-angle must be between 0 and 180"),
    (["--box", "1", "1", "1", "--grains", "50", "--vtk", "g.data"], "name the same file"),
    (["--box", "1", "1", "1", "--grains", "50", "--vtk", "/nonexistent/dir/g.vtu"],
     "cannot write /nonexistent/dir/g.vtu"),
]


@pytest.mark.parametrize("args,message", BAD)
def test_bad_command_line(tmp_path, args, message):
    res = subprocess.run([VORONOI] + args + ["-o", "g.data"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=60)
    assert res.returncode != 0
    assert message in res.stderr, res.stderr
    # nothing was tessellated: no data file with content
    out = tmp_path / "g.data"
    assert not out.exists() or out.stat().st_size == 0


def test_more_grains_than_memory_is_an_error(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))    # 1 GiB
    res = subprocess.run([VORONOI, "--box", "1", "1", "1", "--grains", "100000000", "-o",
                          "g.data"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         preexec_fn=limit)
    assert res.returncode == 1
    assert "out of memory" in res.stderr, res.stderr
