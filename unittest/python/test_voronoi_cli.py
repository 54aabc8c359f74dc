"""ldem-voronoi on bad command lines: an error that names the problem, promptly (a hang
is a failure: each run has a 60 s limit), and no output file where there should be none."""
import os
import subprocess

import pytest

from ldemtest import VORONOI, parse_data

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
    (["--box", "1", "1", "1", "--grains", "50", "--periodic", "xw"],
     "--periodic takes the periodic directions as letters x, y, z"),
    (["--box", "1", "1", "1", "--grains", "50", "--periodic", "xx"], "--periodic names x twice"),
    (["--cylinder", "1", "1", "--grains", "50", "--periodic", "z"], "--periodic needs --box"),
    (["--box", "0.02", "0.03", "0.03", "--lattice", "2", "3", "3", "--lloyd", "0", "--periodic",
      "x"], "shares two facets with one neighbour"),
    (["--box", "1", "1", "1", "--grains", "50", "--pin", "0", "0", "0.5"],
     "--pin 0 0 0.5: the point must lie strictly inside the specimen"),
    (["--box", "1", "1", "1", "--grains", "50", "--pin", "0", "0"], "--pin"),
    (["--box", "1", "1", "1", "--grains", "50", "--pin", "0", "0", "0.1", "--pin", "0", "0",
      "0.1"], "is given twice"),
    (["--box", "1", "1", "1", "--grains", "2", "--pin", "0", "0", "0.1", "--pin", "0", "0.1",
      "0", "--pin", "0.1", "0", "0"], "more --pin points than grains"),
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


SEEDS = [
    ("0 0 0\n0.1 0 0\n", "line 2: the seed lies outside the specimen"),
    ("0 0 0\n0.001 0.002\n", "line 2: expected three numbers x y z"),
    ("0 0 0\n0.001 0.002 0.003 4\n", "line 2: expected three numbers x y z"),
    ("# one seed\n0 0 0\n", "gives fewer than 2 seeds"),
    ("0 0 0\nnan 0 0\n", "line 2: the seed lies outside the specimen"),
    ("0 0 0\n0.001 0 0\n0 0 0\n", "coincident seed"),
]


@pytest.mark.parametrize("text,message", SEEDS)
def test_bad_seeds_file(tmp_path, text, message):
    (tmp_path / "s.txt").write_text(text)
    res = subprocess.run([VORONOI, "--box", "0.02", "0.02", "0.02", "--seeds", "s.txt", "-o",
                          "g.data"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert res.returncode != 0
    assert message in res.stderr, res.stderr


def test_seeds_file_gives_the_nuclei_as_written(tmp_path):
    """--seeds without --lloyd keeps the nuclei: a 2 x 1 x 1 pair of seeds in a 2:1:1 box
    gives two cubes whose centroids are the seeds (two seeds are collinear: the
    tessellation takes its neighbours from the 1D Delaunay triangulation)."""
    (tmp_path / "s.txt").write_text("-0.005 0 0  # left\n0.005 0 0\n")
    res = subprocess.run([VORONOI, "--box", "0.02", "0.01", "0.01", "--seeds", "s.txt", "-o",
                          "g.data", "-q"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0, res.stderr
    _, sec = parse_data(tmp_path / "g.data")
    xs = sorted(float(a[5]) for a in sec["Atoms"])
    assert xs == pytest.approx([-0.005, 0.005], abs=1e-15)
    assert [float(a[2]) for a in sec["Atoms"]] == pytest.approx([1e-6, 1e-6], rel=1e-12)


@pytest.mark.skipif(os.environ.get("LDEM_SANITIZE") == "1",
                    reason="AddressSanitizer reserves terabytes of address space: no run fits "
                    "under an address-space limit")
def test_more_grains_than_memory_is_an_error(tmp_path):
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))    # 1 GiB
    res = subprocess.run([VORONOI, "--box", "1", "1", "1", "--grains", "100000000", "-o",
                          "g.data"], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                         preexec_fn=limit)
    assert res.returncode == 1
    assert "out of memory" in res.stderr, res.stderr


@pytest.mark.parametrize("args,grains,bonds", [
    (["--box", "0.05", "0.05", "0.01", "--lattice", "5", "5", "1", "--lloyd", "0"], 25, 40),
    (["--box", "0.05", "0.05", "0.05", "--grains", "3"], 3, 3),
    (["--box", "0.05", "0.05", "0.05", "--grains", "2"], 2, 1)])
def test_coplanar_and_collinear_seeds_tessellate(tmp_path, args, grains, bonds):
    """One layer of grains (coplanar seeds) and two or three grains (collinear or coplanar
    seeds, whatever the draw) used to stop with 'the seeds are coplanar'."""
    res = subprocess.run([VORONOI] + args + ["-o", "g.data", "-q"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    h, sec = parse_data(tmp_path / "g.data")
    assert h["atoms"] == grains and h["bonds"] == bonds
    V = sum(float(a[2]) for a in sec["Atoms"])
    L = [float(v) for v in args[1:4]]
    assert V == pytest.approx(L[0] * L[1] * L[2], rel=1e-12)
