/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   ldem-voronoi: the command-line pre-processor (see doc/ldem_voronoi.rst).
------------------------------------------------------------------------- */

#include "ldem_voronoi.h"

#include <chrono>
#include <cerrno>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <new>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

using namespace LDEM;
using namespace LDEM::Voronoi;

namespace {

const char *USAGE =
    "usage: ldem-voronoi (--box LX LY LZ [--periodic x|y|z|xy|...|xyz] |\n"
    "                     --cylinder D H [--sides M] [--prism equal-area|inscribed])\n"
    "                    (--grains N | --grain-size L | --lattice NX NY NZ | --seeds FILE)\n"
    "                    [--grade X Y Z R0 RATIO [GROWTH]] [--pin X Y Z]...\n"
    "                    [--seed S] [--lloyd K] [--density RHO]\n"
    "                    [--cleavage-dip DELTA --cleavage-dipdir OMEGA |\n"
    "                     --cleavage-angle THETA --cleavage-axis x|y] [--cleavage-scatter DEG]\n"
    "                    [--types T [--type-fractions f1,...,fT]] [--threads NT]\n"
    "                    [--vtk FILE.vtu] [--quiet] -o FILE.data\n"
    "  sizes in metres, angles in degrees, density in kg/m^3; see doc/ldem_voronoi.rst\n";

[[noreturn]] void fail(const std::string &msg)
{
  std::fprintf(stderr, "ldem-voronoi: ERROR: %s\n%s", msg.c_str(), USAGE);
  std::exit(1);
}

/* the nuclei given by the user: one "x y z" per line (the specimen's frame: centred on
   the origin, the cylinder's axis along z); '#' starts a comment */
std::vector<Vec3> read_seeds(const std::string &path, const Domain &dom)
{
  FILE *fp = std::fopen(path.c_str(), "r");
  if (!fp) fail("--seeds: cannot read " + path);
  std::vector<Vec3> seeds;
  char line[4096];
  int lineno = 0;
  while (std::fgets(line, sizeof(line), fp)) {
    lineno++;
    if (char *c = std::strchr(line, '#')) *c = '\0';
    double v[3];
    char extra[2];
    const int n = std::sscanf(line, "%lf %lf %lf %1s", &v[0], &v[1], &v[2], extra);
    if (n <= 0) continue;    // blank line
    const std::string where = "--seeds " + path + " line " + std::to_string(lineno);
    if (n != 3) {
      std::fclose(fp);
      fail(where + ": expected three numbers x y z");
    }
    const Vec3 x(v[0], v[1], v[2]);
    if (!x.allFinite() || !dom.inside(x)) {
      std::fclose(fp);
      fail(where + ": the seed lies outside the specimen (which is centred on the origin)");
    }
    seeds.push_back(x);
    if (seeds.size() > 100000000) {
      std::fclose(fp);
      fail("--seeds: more than 1e8 seeds");
    }
  }
  std::fclose(fp);
  if (seeds.size() < 2) fail("--seeds: " + path + " gives fewer than 2 seeds");
  return seeds;
}

/* --pin: for each point, the nearest seed not yet pinned moves there (in the order given);
   returns the indices of the pinned seeds, which the Lloyd iterations leave in place */
std::vector<int> pin_seeds(const Domain &dom, const std::vector<Vec3> &pins,
                           std::vector<Vec3> &seeds)
{
  std::vector<int> idx;
  for (const Vec3 &p : pins) {
    char where[160];
    std::snprintf(where, sizeof(where), "--pin %.9g %.9g %.9g", p(0), p(1), p(2));
    if (!p.allFinite() || !dom.inside(p))
      fail(std::string(where) + ": the point must lie strictly inside the specimen (which is "
           "centred on the origin); for a nucleus on a face, pin it a small fraction of a grain "
           "size inside");
    int best = -1;
    double d2 = 0.0;
    for (int i = 0; i < (int) seeds.size(); i++) {
      if (std::find(idx.begin(), idx.end(), i) != idx.end()) continue;
      const double e = (seeds[i] - p).squaredNorm();
      if (best < 0 || e < d2) {
        best = i;
        d2 = e;
      }
    }
    if (best < 0) fail(std::string(where) + ": more --pin points than grains");
    for (int j : idx)
      if ((seeds[j] - p).norm() == 0.0) fail(std::string(where) + " is given twice");
    seeds[best] = p;
    idx.push_back(best);
  }
  return idx;
}

double to_double(const std::string &opt, const char *s)
{
  char *end = nullptr;
  errno = 0;
  const double x = std::strtod(s, &end);
  if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(x))
    fail(opt + ": '" + s + "' is not a number");
  return x;
}

long long to_int(const std::string &opt, const char *s)
{
  char *end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s, &end, 10);
  if (end == s || *end != '\0' || errno == ERANGE) fail(opt + ": '" + s + "' is not an integer");
  return x;
}

double positive(const std::string &opt, double x)
{
  if (!(x > 0.0)) fail(opt + " must be positive");
  return x;
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}    // namespace

static int run(int argc, char **argv);

int main(int argc, char **argv)
{
  // a grain count beyond the memory of the machine: a message instead of an abort
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc &) {
    std::fprintf(stderr, "ldem-voronoi: ERROR: out of memory (about 12 KB per grain are "
                         "needed); ask for fewer grains\n");
    return 1;
  }
}

static int run(int argc, char **argv)
{
  const auto t_start = Clock::now();
  bool have_domain = false, have_n = false, quiet = false;
  Domain dom;
  long long ngrains = 0;
  double grain_size = 0.0;
  int lat[3] = {0, 0, 0};
  int sides = 64;
  bool inscribed = false;
  std::uint64_t seed = 12345;
  int lloyd = -1, threads = 0;    // lloyd: 10, or 0 with --seeds (the nuclei as given)
  GrainOptions gopt;
  bool have_types = false;
  bool have_dip = false, have_dipdir = false, have_angle = false, have_axis = false;
  double dip = 0.0, dipdir = 0.0, cangle = 0.0;
  char caxis = 'x';
  std::string out, vtk, fractions, seeds_file;
  std::vector<Vec3> pins;    // --pin: nuclei kept where they are given
  bool have_grade = false;
  Grading grade;

  std::string cmdline = "ldem-voronoi";
  bool periodic[3] = {false, false, false};
  for (int i = 1; i < argc; i++) cmdline += std::string(" ") + argv[i];

  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto need = [&](int k) {
      if (i + k >= argc) fail(a + " needs " + std::to_string(k) + " argument(s)");
    };
    if (a == "-h" || a == "--help") {
      std::fputs(USAGE, stdout);
      return 0;
    } else if (a == "--box") {
      need(3);
      if (have_domain) fail("give one of --box / --cylinder");
      const double lx = positive(a, to_double(a, argv[i + 1]));
      const double ly = positive(a, to_double(a, argv[i + 2]));
      const double lz = positive(a, to_double(a, argv[i + 3]));
      dom = Domain::box(lx, ly, lz);
      have_domain = true;
      i += 3;
    } else if (a == "--cylinder") {
      need(2);
      if (have_domain) fail("give one of --box / --cylinder");
      const double d = positive(a, to_double(a, argv[i + 1]));
      const double h = positive(a, to_double(a, argv[i + 2]));
      dom = Domain::cylinder(d, h);
      have_domain = true;
      i += 2;
    } else if (a == "--sides") {
      need(1);
      const long long m = to_int(a, argv[++i]);
      if (m < 3 || m > 100000) fail("--sides must be between 3 and 100000");
      sides = (int) m;
    } else if (a == "--prism") {
      need(1);
      const std::string p = argv[++i];
      if (p == "inscribed")
        inscribed = true;
      else if (p == "equal-area")
        inscribed = false;
      else
        fail("--prism must be equal-area or inscribed");
    } else if (a == "--grains") {
      need(1);
      if (have_n) fail("give one of --grains / --grain-size / --lattice / --seeds");
      ngrains = to_int(a, argv[++i]);
      if (ngrains < 2) fail("--grains must be at least 2");
      if (ngrains > 100000000) fail("--grains too large");
      have_n = true;
    } else if (a == "--grain-size") {
      need(1);
      if (have_n) fail("give one of --grains / --grain-size / --lattice / --seeds");
      grain_size = positive(a, to_double(a, argv[++i]));
      have_n = true;
    } else if (a == "--periodic") {
      need(1);
      const std::string dims = argv[++i];
      if (dims.empty() || dims.size() > 3 || dims.find_first_not_of("xyz") != std::string::npos)
        fail("--periodic takes the periodic directions as letters x, y, z (e.g. yz or xyz), "
             "not '" + dims + "'");
      for (char c : dims) {
        if (periodic[c - 'x']) fail("--periodic names " + std::string(1, c) + " twice");
        periodic[c - 'x'] = true;
      }
    } else if (a == "--lattice") {
      need(3);
      if (have_n) fail("give one of --grains / --grain-size / --lattice / --seeds");
      for (int k = 0; k < 3; k++) {
        const long long m = to_int(a, argv[i + 1 + k]);
        if (m < 1 || m > 10000) fail("--lattice counts must be between 1 and 10000");
        lat[k] = (int) m;
      }
      if ((long long) lat[0] * lat[1] * lat[2] < 2) fail("--lattice needs at least 2 grains");
      have_n = true;
      i += 3;
    } else if (a == "--seeds") {
      need(1);
      if (have_n) fail("give one of --grains / --grain-size / --lattice / --seeds");
      seeds_file = argv[++i];
      have_n = true;
    } else if (a == "--grade") {
      // X Y Z R0 RATIO, then GROWTH if the next argument is a number (an
      // option or a file name never is)
      const std::string syn = "--grade X Y Z R0 RATIO [GROWTH]";
      if (i + 5 >= argc) fail(syn + " needs at least 5 numbers");
      if (have_grade) fail("--grade given twice");
      for (int k = 0; k < 3; k++) grade.p[k] = to_double(syn, argv[i + 1 + k]);
      grade.r0 = to_double(syn, argv[i + 4]);
      grade.ratio = to_double(syn, argv[i + 5]);
      i += 5;
      if (i + 1 < argc) {
        char *end = nullptr;
        std::strtod(argv[i + 1], &end);
        if (end != argv[i + 1] && *end == '\0') grade.growth = to_double(syn, argv[++i]);
      }
      have_grade = true;
    } else if (a == "--pin") {
      need(3);
      Vec3 x;
      for (int k = 0; k < 3; k++) x(k) = to_double(a, argv[++i]);
      pins.push_back(x);
    } else if (a == "--seed") {
      need(1);
      const long long s = to_int(a, argv[++i]);
      if (s < 0) fail("--seed must be non-negative");
      seed = (std::uint64_t) s;
    } else if (a == "--lloyd") {
      need(1);
      const long long k = to_int(a, argv[++i]);
      if (k < 0 || k > 100000) fail("--lloyd must be between 0 and 100000");
      lloyd = (int) k;
    } else if (a == "--density") {
      need(1);
      gopt.density = positive(a, to_double(a, argv[++i]));
    } else if (a == "--cleavage-dip") {
      need(1);
      dip = to_double(a, argv[++i]);
      have_dip = true;
    } else if (a == "--cleavage-dipdir") {
      need(1);
      dipdir = to_double(a, argv[++i]);
      have_dipdir = true;
    } else if (a == "--cleavage-angle") {
      need(1);
      cangle = to_double(a, argv[++i]);
      have_angle = true;
    } else if (a == "--cleavage-axis") {
      need(1);
      const std::string ax = argv[++i];
      if (ax != "x" && ax != "y") fail("--cleavage-axis must be x or y");
      caxis = ax[0];
      have_axis = true;
    } else if (a == "--cleavage-scatter") {
      need(1);
      gopt.cleavage_scatter_deg = to_double(a, argv[++i]);
      if (gopt.cleavage_scatter_deg < 0.0 || gopt.cleavage_scatter_deg > 180.0)
        fail("--cleavage-scatter must be between 0 and 180 degrees");
    } else if (a == "--types") {
      need(1);
      const long long t = to_int(a, argv[++i]);
      if (t < 1 || t > 1000) fail("--types must be between 1 and 1000");
      gopt.ntypes = (int) t;
      have_types = true;
    } else if (a == "--type-fractions") {
      need(1);
      fractions = argv[++i];
    } else if (a == "--threads") {
      need(1);
      const long long t = to_int(a, argv[++i]);
      if (t < 0 || t > 1024) fail("--threads must be between 0 (all cores) and 1024");
      threads = (int) t;
    } else if (a == "-o" || a == "--output") {
      need(1);
      out = argv[++i];
    } else if (a == "--vtk") {
      need(1);
      vtk = argv[++i];
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else
      fail("unknown argument '" + a + "'");
  }

  if (!have_domain) fail("no specimen: give --box LX LY LZ or --cylinder D H");
  if (!have_n)
    fail("no grain count: give --grains N, --grain-size L, --lattice NX NY NZ or --seeds FILE");
  if (out.empty()) fail("no output file: give -o FILE.data");
  if (dom.kind == Domain::CYLINDER) {
    dom.sides = sides;
    dom.inscribed = inscribed;
  }
  if (lat[0] > 0 && dom.kind != Domain::BOX) fail("--lattice needs --box");
  if (periodic[0] || periodic[1] || periodic[2]) {
    if (dom.kind != Domain::BOX) fail("--periodic needs --box (a cylinder has no period)");
    for (int d = 0; d < 3; d++) dom.periodic[d] = periodic[d];
  }
  if (have_grade) {
    if (lat[0] > 0) fail("--grade needs --grains or --grain-size (not --lattice)");
    try {
      check_grading(dom, grade);
    } catch (const std::exception &e) {
      fail(e.what());
    }
  }
  {
    // a specimen thinner than the seeds' margin from its surface has no room for a seed
    const Vec3 ext = dom.bbox_hi() - dom.bbox_lo();
    if (ext.minCoeff() < 1e-6 * ext.maxCoeff())
      fail("the specimen is too thin: its smallest extent is below 1e-6 of its largest");
  }
  if (dip < 0.0 || dip > 90.0) fail("--cleavage-dip must be between 0 and 90 degrees");
  if (dipdir < 0.0 || dipdir > 360.0) fail("--cleavage-dipdir must be between 0 and 360 degrees");
  if (cangle < 0.0 || cangle > 180.0) fail("--cleavage-angle must be between 0 and 180 degrees");
  if (!vtk.empty() && vtk == out) fail("--vtk and -o name the same file");
  // an unwritable output fails now, not after the tessellation
  for (const std::string &path : {out, vtk}) {
    if (path.empty()) continue;
    FILE *fp = std::fopen(path.c_str(), "a");
    if (!fp) fail("cannot write " + path);
    std::fclose(fp);
  }
  if ((have_dip || have_dipdir) && (have_angle || have_axis))
    fail("give either --cleavage-dip/--cleavage-dipdir or --cleavage-angle/--cleavage-axis");
  if (have_dip || have_dipdir)
    gopt.cleavage = cleavage_from_dip(dip, dipdir);
  else if (have_angle || have_axis)
    gopt.cleavage = cleavage_from_axis_angle(caxis, cangle);
  if (!fractions.empty()) {
    std::vector<double> f;
    std::size_t p = 0;
    while (p <= fractions.size()) {
      std::size_t q = fractions.find(',', p);
      if (q == std::string::npos) q = fractions.size();
      const std::string tok = fractions.substr(p, q - p);
      const double x = to_double("--type-fractions", tok.c_str());
      if (x < 0.0) fail("--type-fractions must be non-negative");
      f.push_back(x);
      p = q + 1;
    }
    if (!have_types) gopt.ntypes = (int) f.size();    // --type-fractions alone sets T
    if ((int) f.size() != gopt.ntypes)
      fail("--type-fractions needs " + std::to_string(gopt.ntypes) + " values (one per type)");
    double s = 0.0;
    for (double x : f) s += x;
    if (!(s > 0.0)) fail("--type-fractions must not all be zero");
    gopt.type_fractions = f;
  }
  gopt.seed = seed;

  std::vector<Vec3> seeds;
  if (!seeds_file.empty()) {
    if (have_grade) fail("--grade draws the seeds; it cannot be combined with --seeds");
    seeds = read_seeds(seeds_file, dom);
  } else if (lat[0] > 0)
    seeds = lattice_seeds(dom, lat[0], lat[1], lat[2]);
  else if (have_grade) {
    // --grain-size L is the finest size s0; --grains N fixes s0 through the
    // integral of 1/s^3 (the expected number of grains)
    try {
      if (grain_size > 0.0) {
        grade.s0 = grain_size;
        const double n = std::round(graded_count(dom, grade));
        if (n < 2) fail("--grain-size with --grade gives fewer than 2 grains");
        if (n > 1e8) fail("--grain-size with --grade gives too many grains");
        ngrains = (long long) n;
      } else
        grade.s0 = graded_s0(dom, grade, (double) ngrains);
      seeds = graded_seeds(dom, grade, (int) ngrains, seed);
    } catch (const std::runtime_error &e) {
      std::fprintf(stderr, "ldem-voronoi: ERROR: %s\n", e.what());
      return 1;
    }
  } else {
    if (grain_size > 0.0) {
      const double n = std::round(dom.exact_volume() / (grain_size * grain_size * grain_size));
      if (n < 2) fail("--grain-size gives fewer than 2 grains");
      if (n > 1e8) fail("--grain-size gives too many grains");
      ngrains = (long long) n;
    }
    try {
      seeds = random_seeds(dom, (int) ngrains, seed);
    } catch (const std::runtime_error &e) {
      std::fprintf(stderr, "ldem-voronoi: ERROR: %s\n", e.what());
      return 1;
    }
  }

  Tessellation tess;
  std::vector<Grain> grains;
  Summary s;
  double t_grains = 0.0, t_write = 0.0, t_vtk = 0.0;
  try {
    TessellateOptions topt;
    topt.lloyd = lloyd >= 0 ? lloyd : (seeds_file.empty() ? 10 : 0);
    topt.threads = threads;
    if (have_grade) topt.grading = grade;
    topt.pinned = pin_seeds(dom, pins, seeds);
    tess = tessellate(dom, seeds, topt);
    auto t0 = Clock::now();
    grains = make_grains(tess, gopt);
    s = summarize(tess, grains);
    t_grains = seconds_since(t0);
    std::string err;
    t0 = Clock::now();
    if (!write_data(out, cmdline, tess, grains, err)) fail(err);
    t_write = seconds_since(t0);
    if (!vtk.empty()) {
      t0 = Clock::now();
      if (!write_vtk(vtk, tess, grains, err)) fail(err);
      t_vtk = seconds_since(t0);
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "ldem-voronoi: ERROR: %s\n", e.what());
    return 1;
  }

  if (!quiet) {
    const TessellationStats &st = tess.stats;
    std::printf("ldem-voronoi: %s\n", out.c_str());
    if (dom.kind == Domain::BOX)
      std::printf("  specimen        box %.6g x %.6g x %.6g m\n", dom.L[0], dom.L[1], dom.L[2]);
    else {
      const double R = 0.5 * dom.D, rc = dom.circumradius(), ap = dom.apothem();
      std::printf("  specimen        cylinder D %.6g m, H %.6g m: %s prism of %d sides, rc = %.9g m "
                  "(rc - R = %+.3e R, R - apothem = %+.3e R)\n",
                  dom.D, dom.H, dom.inscribed ? "inscribed" : "equal-area", dom.sides, rc,
                  (rc - R) / R, (R - ap) / R);
    }
    if (have_grade)
      std::printf("  grading         s0 = %.6g m within R0 = %.6g m of (%.6g, %.6g, %.6g), growth %.6g, "
                  "%.6g m (RATIO %.6g) beyond r = %.6g m\n",
                  grade.s0, grade.r0, grade.p[0], grade.p[1], grade.p[2], grade.growth,
                  grade.ratio * grade.s0, grade.ratio, grade.r_cap());
    std::printf("  grains          %d\n", s.grains);
    std::printf("  bonds           %d  (mean %.4g per grain)\n", s.bonds, s.mean_bonds);
    std::printf("  vertices/faces  %d / %d\n", s.vertices, s.faces);
    std::printf("  volume          %.17g m^3, exact %.17g m^3, rel. error %+.3e\n", s.volume,
                s.exact_volume, s.volume_rel_error);
    if (dom.kind == Domain::CYLINDER)
      std::printf("                  prism volume %.17g m^3, rel. error %+.3e\n",
                  s.polyhedron_volume, s.polyhedron_rel_error);
    std::printf("  max |sum A n| / sum A per grain  %.3e\n", s.max_area_vector_rel);
    std::printf("  facet area      min %.4e  mean %.4e  max %.4e m^2\n", s.area_min, s.area_mean,
                s.area_max);
    std::printf("  nucleus dist h  min %.4e  mean %.4e  max %.4e m  (min/mean %.4f)\n", s.h_min,
                s.h_mean, s.h_max, s.h_mean > 0 ? s.h_min / s.h_mean : 0.0);
    std::printf("  tiny facets     %d removed (area < %.3e m^2), %d one-sided dropped, "
                "largest %.3e m^2\n",
                st.removed_small, st.min_area, st.dropped_unmatched, st.dropped_max_area);
    std::printf("  Lloyd           %d iterations, %.3f s\n", st.lloyd_iterations, st.t_lloyd);
    std::printf("  timings         final tessellation %.3f s (Delaunay total %.3f s, clipping "
                "total %.3f s), grains %.3f s, writing %.3f s",
                st.t_final, st.t_delaunay, st.t_cells, t_grains, t_write);
    if (!vtk.empty()) std::printf(", vtk %.3f s", t_vtk);
    std::printf(", total %.3f s\n", seconds_since(t_start));
    std::printf("  peak RSS        %.1f MB\n", peak_rss_mb());
  }
  return 0;
}
