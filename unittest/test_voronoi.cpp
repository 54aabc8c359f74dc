// Unit tests of the ldem-voronoi core (tools/voronoi/ldem_voronoi.h): the
// bounded Voronoi tessellation, grain properties and the data-file writer.

#include "ldem_voronoi.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace LDEM;
using namespace LDEM::Voronoi;

namespace {

int find_face(const ConvexPolyhedron &c, std::int64_t tag)
{
  for (int f = 0; f < (int) c.faces.size(); f++)
    if (c.faces[f].tag == tag) return f;
  return -1;
}

double mean_interior_area(const Tessellation &T)
{
  double s = 0.0;
  int n = 0;
  for (const auto &c : T.cells)
    for (int f = 0; f < (int) c.faces.size(); f++)
      if (c.faces[f].tag > 0) {
        s += c.facet(f).area;
        n++;
      }
  return s / n;
}

// the tests share a few tessellations (built once)
const Tessellation &box1000()
{
  static const Tessellation T = [] {
    const Domain d = Domain::box(0.05, 0.04, 0.03);
    TessellateOptions o;
    o.lloyd = 0;    // raw Poisson-Voronoi: the harder case (slivers, tiny facets)
    return tessellate(d, random_seeds(d, 1000, 42), o);
  }();
  return T;
}

const Tessellation &cylinder(bool inscribed)
{
  static const Tessellation Te = [] {
    const Domain d = Domain::cylinder(0.054, 0.135, 64, false);
    TessellateOptions o;
    o.lloyd = 3;
    return tessellate(d, random_seeds(d, 1000, 7), o);
  }();
  static const Tessellation Ti = [] {
    const Domain d = Domain::cylinder(0.054, 0.135, 64, true);
    TessellateOptions o;
    o.lloyd = 3;
    return tessellate(d, random_seeds(d, 1000, 7), o);
  }();
  return inscribed ? Ti : Te;
}

std::string temp_dir()
{
  static std::string dir;
  if (dir.empty()) {
    const char *t = std::getenv("TMPDIR");
    std::string tmpl = std::string(t && *t ? t : "/tmp") + "/ldem_voronoi_test_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) return "/tmp";
    dir = buf.data();
  }
  return dir;
}

}    // namespace

/* ---------------------------------------------------------------------- */

TEST(Voronoi, DomainGeometry)
{
  const Domain b = Domain::box(1.0, 2.0, 3.0);
  EXPECT_DOUBLE_EQ(b.exact_volume(), 6.0);
  EXPECT_NEAR(b.polyhedron().mass_properties().volume, 6.0, 1e-14);
  EXPECT_EQ(b.planes().size(), 6u);

  const int M = 64;
  const double R = 0.027, H = 0.135;
  const Domain c = Domain::cylinder(2 * R, H, M, false);
  EXPECT_NEAR(c.circumradius(), R * std::sqrt(2 * M_PI / (M * std::sin(2 * M_PI / M))), 1e-17);
  EXPECT_NEAR(c.polyhedron_volume(), M_PI * R * R * H, 1e-15 * M_PI * R * R * H);
  EXPECT_NEAR(c.polyhedron().mass_properties().volume, c.exact_volume(), 1e-13 * c.exact_volume());
  // the equal-area polygon straddles the circle
  EXPECT_GT(c.circumradius(), R);
  EXPECT_LT(c.apothem(), R);
  // its face planes are the polyhedron's
  const ConvexPolyhedron p = c.polyhedron();
  for (const auto &pl : c.planes())
    for (const Vec3 &v : p.verts) EXPECT_LE(pl.n.dot(v) - pl.d, 1e-15);
  const Domain ci = Domain::cylinder(2 * R, H, M, true);
  EXPECT_DOUBLE_EQ(ci.circumradius(), R);
  EXPECT_NEAR(1.0 - ci.polyhedron_volume() / ci.exact_volume(),
              1.0 - M * std::sin(2 * M_PI / M) / (2 * M_PI), 1e-14);
  // bounding box contains the prism
  for (const Vec3 &v : p.verts)
    for (int k = 0; k < 3; k++) {
      EXPECT_LE(v[k], c.bbox_hi()[k]);
      EXPECT_GE(v[k], c.bbox_lo()[k]);
    }
  // seeds inside
  for (const Vec3 &x : random_seeds(c, 2000, 3)) EXPECT_TRUE(c.inside(x));
}

TEST(Voronoi, BoxVolumesSum)
{
  const Tessellation &T = box1000();
  ASSERT_EQ(T.cells.size(), 1000u);
  double V = 0.0;
  for (const auto &c : T.cells) {
    const double v = c.mass_properties().volume;
    EXPECT_GT(v, 0.0);
    V += v;
  }
  EXPECT_NEAR(V, T.domain.exact_volume(), 1e-10 * T.domain.exact_volume());
  std::printf("[ box 1000 ] volume rel. error %.3e, %d tiny faces removed, %d one-sided dropped\n",
              V / T.domain.exact_volume() - 1.0, T.stats.removed_small, T.stats.dropped_unmatched);
}

TEST(Voronoi, BoxFacetsMatchAcrossGrains)
{
  const Tessellation &T = box1000();
  const double amean = mean_interior_area(T);
  int checked = 0;
  double worst_area = 0.0, worst_avec = 0.0, worst_normal = 0.0;
  for (int i = 0; i < (int) T.cells.size(); i++) {
    const auto &c = T.cells[i];
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const std::int64_t j = c.faces[f].tag;
      if (j <= 0) continue;
      ASSERT_NE(j, i + 1);
      ASSERT_LE(j, (std::int64_t) T.cells.size());
      const int g = find_face(T.cells[j - 1], i + 1);
      ASSERT_GE(g, 0) << "face " << i + 1 << "|" << j << " missing on grain " << j;
      const FacetProperties a = c.facet(f), b = T.cells[j - 1].facet(g);
      EXPECT_NEAR(a.area, b.area, 1e-12 * amean);
      EXPECT_LT((a.area * a.normal + b.area * b.normal).norm(), 1e-12 * amean);
      // the normal itself: exact for any facet that is not itself round-off sized
      if (a.area > 1e-4 * amean) {
        EXPECT_LT((a.normal + b.normal).norm(), 1e-12);
        worst_normal = std::max(worst_normal, (a.normal + b.normal).norm());
      }
      EXPECT_LT((a.centroid - b.centroid).norm(), 1e-12 * std::sqrt(amean));
      // the face lies on the bisector of the two nuclei
      const Vec3 xi = T.seeds[i], xj = T.seeds[j - 1];
      EXPECT_NEAR((a.centroid - xi).norm(), (a.centroid - xj).norm(), 1e-12 * std::sqrt(amean));
      worst_area = std::max(worst_area, std::abs(a.area - b.area) / amean);
      worst_avec = std::max(worst_avec, (a.area * a.normal + b.area * b.normal).norm() / amean);
      checked++;
    }
  }
  EXPECT_GT(checked, 10000);
  std::printf("[ box 1000 ] %d facet sides: max |dA|/A_mean %.2e, max |A1 n1 + A2 n2|/A_mean %.2e, "
              "max |n1 + n2| %.2e\n",
              checked, worst_area, worst_avec, worst_normal);
}

TEST(Voronoi, BoxCellsClosed)
{
  const Tessellation &T = box1000();
  double worst = 0.0;
  for (const auto &c : T.cells) {
    double S = 0.0;
    Vec3 s = Vec3::Zero();
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const FacetProperties fp = c.facet(f);
      S += fp.area;
      s += fp.area * fp.normal;
      EXPECT_GE(c.faces[f].v.size(), 3u);
      EXPECT_GE(fp.area, T.stats.min_area);
    }
    EXPECT_LT(s.norm(), 1e-12 * S);
    worst = std::max(worst, s.norm() / S);
    // boundary tags only from the box
    for (const auto &f : c.faces) EXPECT_TRUE(f.tag > 0 || (f.tag >= -6 && f.tag <= -1));
  }
  std::printf("[ box 1000 ] max |sum A n| / sum A = %.2e\n", worst);
}

TEST(Voronoi, CellsMatchBruteForceClipping)
{
  // the tessellation (Delaunay neighbours, early exit, FastCell) against the
  // plain kernel: the box clipped by the bisectors of ALL other seeds
  const Tessellation &T = box1000();
  const Domain &d = T.domain;
  const int n = T.seeds.size();
  const double eps = 1e-12 * d.size();
  for (int i = 0; i < n; i += 37) {
    std::vector<std::pair<double, int>> ord;
    for (int j = 0; j < n; j++)
      if (j != i) ord.emplace_back((T.seeds[j] - T.seeds[i]).squaredNorm(), j);
    std::sort(ord.begin(), ord.end());
    ConvexPolyhedron c = d.polyhedron();
    const Vec3 xi = T.seeds[i];
    for (const auto &o : ord) {
      const Vec3 xj = T.seeds[o.second];
      const Vec3 nrm = (xj - xi).normalized();
      c.clip(nrm, nrm.dot(xi + xj) / 2.0, o.second + 1, eps);
    }
    c.remove_small_faces(T.stats.min_area);
    const MassProperties a = c.mass_properties(), b = T.cells[i].mass_properties();
    EXPECT_NEAR(a.volume, b.volume, 1e-12 * b.volume);
    EXPECT_LT((a.centroid - b.centroid).norm(), 1e-12 * std::cbrt(b.volume));
    std::set<std::int64_t> ta, tb;
    for (const auto &f : c.faces) ta.insert(f.tag);
    for (const auto &f : T.cells[i].faces) tb.insert(f.tag);
    EXPECT_EQ(ta, tb) << "grain " << i + 1;
  }
}

TEST(Voronoi, LatticeGivesCubes)
{
  const double L = 0.01;
  const Domain d = Domain::box(5 * L, 4 * L, 3 * L);
  TessellateOptions o;
  o.lloyd = 0;
  const Tessellation T = tessellate(d, lattice_seeds(d, 5, 4, 3), o);
  ASSERT_EQ(T.cells.size(), 60u);
  const double V = L * L * L, I = V * L * L / 6.0;
  for (int i = 0; i < 60; i++) {
    const ConvexPolyhedron &c = T.cells[i];
    EXPECT_EQ(c.verts.size(), 8u);
    EXPECT_EQ(c.faces.size(), 6u);
    const MassProperties mp = c.mass_properties();
    EXPECT_NEAR(mp.volume, V, 1e-12 * V);
    EXPECT_LT((mp.centroid - T.seeds[i]).norm(), 1e-12 * L);
    EXPECT_LT((mp.inertia - I * Mat3::Identity()).norm(), 1e-12 * I);
    for (int f = 0; f < 6; f++) {
      const FacetProperties fp = c.facet(f);
      EXPECT_NEAR(fp.area, L * L, 1e-12 * L * L);
      EXPECT_NEAR(fp.Jss, L * L * L * L / 12.0, 1e-12 * L * L * L * L);
      EXPECT_NEAR(fp.Jtt, L * L * L * L / 12.0, 1e-12 * L * L * L * L);
    }
  }
  EXPECT_EQ(make_bonds(T).size(), (size_t) (4 * 4 * 3 + 5 * 3 * 3 + 5 * 4 * 2));
  EXPECT_EQ(T.stats.dropped_unmatched, 0);
  // grain properties of a cube
  GrainOptions g;
  g.density = 2650.0;
  const std::vector<Grain> gr = make_grains(T, g);
  for (int i = 0; i < 60; i++) {
    EXPECT_NEAR(gr[i].mass, 2650.0 * V, 1e-12 * 2650.0 * V);
    for (int k = 0; k < 3; k++) EXPECT_NEAR(gr[i].moments[k], 2650.0 * I, 1e-12 * 2650.0 * I);
    EXPECT_NEAR(gr[i].radius, 0.5 * L, 1e-12 * L);
    for (int f = 0; f < 6; f++) EXPECT_NEAR(gr[i].h[f], L, 1e-12 * L);    // interior or surface
  }
  const Summary s = summarize(T, gr);
  EXPECT_NEAR(s.h_min / s.h_mean, 1.0, 1e-12);
  EXPECT_NEAR(s.volume_rel_error, 0.0, 1e-12);
}

TEST(Voronoi, CylinderEqualAreaVolume)
{
  const Tessellation &T = cylinder(false);
  double V = 0.0;
  for (const auto &c : T.cells) V += c.mass_properties().volume;
  const double Vc = T.domain.exact_volume();
  EXPECT_NEAR(V, Vc, 1e-10 * Vc);
  // tags: neighbours, bottom/top -5/-6, side -10; side faces lie on the prism
  const double R = 0.5 * T.domain.D, ap = T.domain.apothem();
  int nside = 0;
  for (const auto &c : T.cells)
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const std::int64_t t = c.faces[f].tag;
      ASSERT_TRUE(t > 0 || t == -5 || t == -6 || t == -10) << t;
      const FacetProperties fp = c.facet(f);
      if (t == -10) {
        nside++;
        EXPECT_NEAR(fp.normal[2], 0.0, 1e-12);
        EXPECT_NEAR(fp.centroid.head<2>().dot(fp.normal.head<2>()), ap, 1e-12 * R);
      } else if (t == -5 || t == -6) {
        EXPECT_NEAR(std::abs(fp.normal[2]), 1.0, 1e-12);
        EXPECT_NEAR(std::abs(fp.centroid[2]), 0.5 * T.domain.H, 1e-12 * T.domain.H);
      }
    }
  EXPECT_GT(nside, 100);
  std::printf("[ cylinder equal-area ] volume rel. error vs pi R^2 H: %.3e\n", V / Vc - 1.0);
}

TEST(Voronoi, CylinderInscribedVolume)
{
  const Tessellation &T = cylinder(true);
  double V = 0.0;
  for (const auto &c : T.cells) V += c.mass_properties().volume;
  const double Vc = T.domain.exact_volume(), M = T.domain.sides;
  const double err = 1.0 - M * std::sin(2 * M_PI / M) / (2 * M_PI);    // 1.6e-3 for M = 64
  EXPECT_NEAR(1.0 - V / Vc, err, 1e-10);
  std::printf("[ cylinder inscribed ] volume deficit %.6e (formula %.6e)\n", 1.0 - V / Vc, err);
}

TEST(Voronoi, LloydNarrowsNucleusDistances)
{
  const Domain d = Domain::cylinder(0.054, 0.135, 64, false);
  const std::vector<Vec3> seeds = random_seeds(d, 1000, 99);
  double prev_ratio = 0.0, prev_cv = 1e30;
  for (int k : {0, 2, 10}) {
    TessellateOptions o;
    o.lloyd = k;
    const Tessellation T = tessellate(d, seeds, o);
    EXPECT_EQ(T.stats.lloyd_iterations, k);
    const std::vector<Grain> g = make_grains(T, GrainOptions());
    const Summary s = summarize(T, g);
    // coefficient of variation of the grain volumes
    double m = 0.0, m2 = 0.0;
    for (const auto &gr : g) {
      m += gr.volume;
      m2 += gr.volume * gr.volume;
    }
    m /= g.size();
    const double cv = std::sqrt(std::max(0.0, m2 / g.size() - m * m)) / m;
    std::printf("[ Lloyd %2d ] h min/mean %.4f, volume CV %.4f, bonds/grain %.3f\n", k,
                s.h_min / s.h_mean, cv, s.mean_bonds);
    EXPECT_GT(s.h_min / s.h_mean, prev_ratio);
    EXPECT_LT(cv, prev_cv);
    prev_ratio = s.h_min / s.h_mean;
    prev_cv = cv;
    // the nuclei are the final seeds: every cell contains its nucleus
    for (int i = 0; i < (int) T.cells.size(); i += 50)
      EXPECT_GT(T.cells[i].inscribed_radius(T.seeds[i]), 0.0);
  }
}

TEST(Voronoi, GrainProperties)
{
  const Tessellation &T = cylinder(false);
  GrainOptions o;
  o.density = 2700.0;
  o.cleavage = cleavage_from_dip(30.0, 90.0);
  const std::vector<Grain> g = make_grains(T, o);
  ASSERT_EQ(g.size(), T.cells.size());
  for (int i = 0; i < (int) g.size(); i++) {
    const MassProperties mp = T.cells[i].mass_properties();
    EXPECT_DOUBLE_EQ(g[i].mass, 2700.0 * g[i].volume);
    EXPECT_GT(g[i].radius, 0.0);
    // the contact sphere is inside the grain: no overlap with any neighbour
    EXPECT_LE(g[i].radius, T.cells[i].inscribed_radius(g[i].x) + 1e-18);
    EXPECT_LE(g[i].moments[0], g[i].moments[1]);
    EXPECT_LE(g[i].moments[1], g[i].moments[2]);
    const double qn = g[i].q[0] * g[i].q[0] + g[i].q[1] * g[i].q[1] + g[i].q[2] * g[i].q[2] +
        g[i].q[3] * g[i].q[3];
    EXPECT_NEAR(qn, 1.0, 1e-14);
    // the quaternion diagonalises the inertia: R^T I R = diag(moments)
    const Mat3 R = quat_to_rotation(g[i].q);
    const Mat3 D = R.transpose() * (2700.0 * mp.inertia) * R;
    const double scale = g[i].moments[2];
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        EXPECT_NEAR(D(a, b), a == b ? g[i].moments[a] : 0.0, 1e-10 * scale);
    EXPECT_LT((g[i].cleavage - Vec3(0.0, 0.5, std::sqrt(3.0) / 2)).norm(), 1e-15);
    // h: interior = nucleus distance, surface = twice the nucleus-plane distance > 0
    for (int f = 0; f < (int) T.cells[i].faces.size(); f++) {
      EXPECT_GT(g[i].h[f], 0.0);
      const std::int64_t j = T.cells[i].faces[f].tag;
      if (j > 0) EXPECT_DOUBLE_EQ(g[i].h[f], (T.seeds[j - 1] - T.seeds[i]).norm());
    }
  }
}

TEST(Voronoi, CleavageAndTypes)
{
  EXPECT_LT((cleavage_from_dip(0, 0) - Vec3(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT((cleavage_from_dip(90, 0) - Vec3(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((cleavage_from_axis_angle('y', 90) - Vec3(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((cleavage_from_axis_angle('x', 90) - Vec3(0, -1, 0)).norm(), 1e-15);
  EXPECT_LT((cleavage_from_axis_angle('x', 0) - Vec3(0, 0, 1)).norm(), 1e-15);

  const Tessellation &T = cylinder(false);
  GrainOptions o;
  o.cleavage = cleavage_from_axis_angle('y', 45.0);
  o.cleavage_scatter_deg = 10.0;
  o.ntypes = 3;
  o.type_fractions = {0.5, 0.3, 0.2};
  o.seed = 5;
  const std::vector<Grain> g = make_grains(T, o);
  std::map<int, int> count;
  double maxang = 0.0;
  for (const Grain &gr : g) {
    count[gr.type]++;
    EXPECT_NEAR(gr.cleavage.norm(), 1.0, 1e-14);
    maxang = std::max(maxang, std::acos(std::min(1.0, gr.cleavage.dot(o.cleavage))) * 180 / M_PI);
  }
  EXPECT_LE(maxang, 10.0 + 1e-9);
  EXPECT_GT(maxang, 8.0);
  EXPECT_EQ(count[1], 500);
  EXPECT_EQ(count[2], 300);
  EXPECT_EQ(count[3], 200);
  // reproducible
  const std::vector<Grain> g2 = make_grains(T, o);
  for (size_t i = 0; i < g.size(); i++) {
    EXPECT_EQ(g[i].type, g2[i].type);
    EXPECT_EQ(g[i].cleavage, g2[i].cleavage);
  }
}

TEST(Voronoi, Errors)
{
  const Domain d = Domain::box(1, 1, 1);
  EXPECT_THROW(tessellate(d, {Vec3(0.1, 0.1, 0.1)}), std::runtime_error);
  std::vector<Vec3> s = random_seeds(d, 20, 1);
  s.push_back(s[3]);    // coincident seeds
  EXPECT_THROW(tessellate(d, s), std::runtime_error);
  std::vector<Vec3> out = random_seeds(d, 20, 1);
  out.push_back(Vec3(2, 0, 0));    // outside the domain
  EXPECT_THROW(tessellate(d, out), std::runtime_error);
  EXPECT_THROW(lattice_seeds(Domain::cylinder(1, 1), 2, 2, 2), std::runtime_error);
}

TEST(Voronoi, DoubleFormatMatchesPrintf)
{
  // the writer uses std::to_chars(general, 17); it must equal %.17g
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-30.0, 30.0);
  for (int k = 0; k < 2000; k++) {
    const double x = (k % 3 ? 1 : -1) * std::pow(10.0, U(rng)) * (k % 7 == 0 ? 0.0 : 1.0);
    char a[64], b[64];
    std::snprintf(a, sizeof a, "%.17g", x);
    auto r = std::to_chars(b, b + sizeof b, x, std::chars_format::general, 17);
    *r.ptr = '\0';
    ASSERT_STREQ(a, b);
    EXPECT_EQ(std::strtod(a, nullptr), x);
  }
}

TEST(Voronoi, DataFileParsesBack)
{
  const Tessellation &T = cylinder(false);
  GrainOptions o;
  o.ntypes = 2;
  o.cleavage_scatter_deg = 5.0;
  const std::vector<Grain> g = make_grains(T, o);
  const std::string file = temp_dir() + "/cyl.data";
  std::string err;
  ASSERT_TRUE(write_data(file, "ldem-voronoi --cylinder 0.054 0.135 --grains 1000", T, g, err))
      << err;
  const std::string vtk = temp_dir() + "/cyl.vtu";
  ASSERT_TRUE(write_vtk(vtk, T, g, err)) << err;

  std::ifstream in(file);
  ASSERT_TRUE(in.good());
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  for (size_t k = 0; k < lines.size(); k++) ASSERT_LT(lines[k].size(), 254u) << "line " << k + 1;
  EXPECT_EQ(lines[0].rfind("LDEM grains: ldem-voronoi", 0), 0u);
  EXPECT_EQ(lines[1], "# read with:");
  EXPECT_EQ(lines[2], "#   atom_style grain");
  EXPECT_EQ(lines[3], "#   read_data FILE fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices "
                      "Vertices fix LDEM_GRAINS faces Faces");

  // header
  std::map<std::string, long long> header;
  std::map<std::string, std::pair<double, double>> bounds;
  size_t k = 4;
  for (; k < lines.size(); k++) {
    const std::string &l = lines[k];
    if (l.empty()) continue;
    if (std::isalpha((unsigned char) l[0])) break;    // first section
    std::istringstream ss(l);
    double a, b;
    std::string w1, w2;
    ss >> a;
    if (l.find("lo ") != std::string::npos) {
      ss >> b >> w1 >> w2;
      bounds[w1] = {a, b};
    } else {
      std::string rest;
      std::getline(ss >> std::ws, rest);
      header[rest] = (long long) a;
    }
  }
  const Summary s = summarize(T, g);
  EXPECT_EQ(header["atoms"], 1000);
  EXPECT_EQ(header["atom types"], 2);
  EXPECT_EQ(header["bonds"], s.bonds);
  EXPECT_EQ(header["bond types"], 1);
  EXPECT_EQ(header["vertices"], s.vertices);
  EXPECT_EQ(header["faces"], s.faces);
  ASSERT_EQ(bounds.size(), 3u);
  EXPECT_NEAR(bounds["xlo"].second, 0.027 * 1.1, 1e-12);
  EXPECT_NEAR(bounds["zlo"].first, -0.0675 * 1.1, 1e-12);

  // sections, in order, with their line counts
  const std::vector<std::string> order = {"Atoms # grain", "Bonds", "Grains", "Vertices", "Faces"};
  const std::vector<long long> expect = {1000, s.bonds, 1000, s.vertices, s.faces};
  std::map<std::string, std::vector<std::string>> body;
  size_t sec = 0;
  while (k < lines.size()) {
    ASSERT_LT(sec, order.size());
    ASSERT_EQ(lines[k], order[sec]);
    ASSERT_TRUE(lines[k + 1].empty());
    k += 2;
    auto &b = body[order[sec]];
    while (k < lines.size() && !lines[k].empty()) b.push_back(lines[k++]);
    while (k < lines.size() && lines[k].empty()) k++;
    EXPECT_EQ((long long) b.size(), expect[sec]) << order[sec];
    sec++;
  }
  EXPECT_EQ(sec, order.size());

  // values round-trip bit for bit; the faces' vertex loops are outward
  for (int i = 0; i < 1000; i += 97) {
    std::istringstream ss(body["Atoms # grain"][i]);
    long long id, type;
    std::string vs, ms, rs;
    ss >> id >> type >> vs >> ms >> rs;
    EXPECT_EQ(id, i + 1);
    EXPECT_EQ(type, g[i].type);
    EXPECT_EQ(std::strtod(vs.c_str(), nullptr), g[i].volume);
    EXPECT_EQ(std::strtod(ms.c_str(), nullptr), g[i].mass);
    EXPECT_EQ(std::strtod(rs.c_str(), nullptr), g[i].radius);
  }
  // rebuild every grain from Vertices + Faces and compare
  std::vector<ConvexPolyhedron> P(1000);
  for (const std::string &l : body["Vertices"]) {
    std::istringstream ss(l);
    int id, kk;
    double x, y, z;
    ss >> id >> kk >> x >> y >> z;
    ASSERT_EQ(kk, (int) P[id - 1].verts.size());
    P[id - 1].verts.emplace_back(x, y, z);
  }
  for (const std::string &l : body["Faces"]) {
    std::istringstream ss(l);
    int id, kk, nv;
    long long nb;
    double h;
    ss >> id >> kk >> nb >> h >> nv;
    ConvexPolyhedron::Face f;
    f.tag = nb;
    for (int m = 0; m < nv; m++) {
      int v;
      ss >> v;
      ASSERT_GE(v, 0);
      ASSERT_LT(v, (int) P[id - 1].verts.size());
      f.v.push_back(v);
    }
    ASSERT_EQ(kk, (int) P[id - 1].faces.size());
    EXPECT_EQ(h, g[id - 1].h[kk]);
    P[id - 1].faces.push_back(f);
  }
  for (int i = 0; i < 1000; i++) {
    ASSERT_EQ(P[i].faces.size(), T.cells[i].faces.size());
    EXPECT_EQ(P[i].mass_properties().volume, g[i].volume);
    for (int f = 0; f < (int) P[i].faces.size(); f++) {
      const FacetProperties fp = P[i].facet(f);
      EXPECT_GT(fp.normal.dot(fp.centroid - g[i].x), 0.0);
    }
  }
  // bonds: i < j, each a shared facet
  for (const std::string &l : body["Bonds"]) {
    std::istringstream ss(l);
    int id, type, a, b;
    ss >> id >> type >> a >> b;
    EXPECT_EQ(type, 1);
    ASSERT_LT(a, b);
    EXPECT_GE(find_face(T.cells[a - 1], b), 0);
  }
  // the VTK file names polyhedron cells
  std::ifstream vin(vtk);
  std::stringstream vss;
  vss << vin.rdbuf();
  const std::string v = vss.str();
  EXPECT_NE(v.find("NumberOfCells=\"1000\""), std::string::npos);
  EXPECT_NE(v.find("Name=\"faceoffsets\""), std::string::npos);
  EXPECT_NE(v.find("\n42\n"), std::string::npos);
  std::remove(file.c_str());
  std::remove(vtk.c_str());
  rmdir(temp_dir().c_str());
}
