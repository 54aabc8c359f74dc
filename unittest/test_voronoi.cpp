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

// the plain kernel against the tessellation's cell i: `c` clipped by the bisectors of
// the points pts with xi (nearest first, tagged tags[k]) has its volume, centroid and
// set of face tags
void expect_brute_force_cell(const Tessellation &T, int i, ConvexPolyhedron c,
                             const std::vector<Vec3> &pts, const std::vector<int> &tags)
{
  const double eps = 1e-12 * T.domain.size();
  const Vec3 xi = T.seeds[i];
  std::vector<std::pair<double, int>> ord;
  for (int k = 0; k < (int) pts.size(); k++) ord.emplace_back((pts[k] - xi).squaredNorm(), k);
  std::sort(ord.begin(), ord.end());
  for (const auto &o : ord) {
    const Vec3 xj = pts[o.second];
    const Vec3 nrm = (xj - xi).normalized();
    c.clip(nrm, nrm.dot(xi + xj) / 2.0, tags[o.second], eps);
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

// every interior face of grain i with neighbour j exists on grain j with
// neighbour i: same area, opposite normal, same centroid, on the bisector of
// the two nuclei.  Returns the number of facet sides checked.
int check_facets_match(const Tessellation &T, const char *name)
{
  const double amean = mean_interior_area(T);
  int checked = 0;
  double worst_area = 0.0, worst_avec = 0.0, worst_normal = 0.0;
  for (int i = 0; i < (int) T.cells.size(); i++) {
    const auto &c = T.cells[i];
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const std::int64_t j = c.faces[f].tag;
      if (j <= 0) continue;
      EXPECT_NE(j, i + 1);
      EXPECT_LE(j, (std::int64_t) T.cells.size());
      if (j == i + 1 || j > (std::int64_t) T.cells.size()) return checked;
      const int g = find_face(T.cells[j - 1], i + 1);
      EXPECT_GE(g, 0) << "face " << i + 1 << "|" << j << " missing on grain " << j;
      if (g < 0) return checked;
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
  std::printf("[ %s ] %d facet sides: max |dA|/A_mean %.2e, max |A1 n1 + A2 n2|/A_mean %.2e, "
              "max |n1 + n2| %.2e\n",
              name, checked, worst_area, worst_avec, worst_normal);
  return checked;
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
  EXPECT_GT(check_facets_match(box1000(), "box 1000"), 10000);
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
  const int n = T.seeds.size();
  for (int i = 0; i < n; i += 37) {
    std::vector<Vec3> pts;
    std::vector<int> tags;
    for (int j = 0; j < n; j++)
      if (j != i) {
        pts.push_back(T.seeds[j]);
        tags.push_back(j + 1);
      }
    expect_brute_force_cell(T, i, T.domain.polyhedron(), pts, tags);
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

// --pin: a pinned seed stays where it was put through the Lloyd iterations, the others
// move, and a nucleus just inside a face makes the cell that face cuts through its nucleus
TEST(Voronoi, PinnedSeedStaysThroughLloyd)
{
  const double Lb = 0.1;
  const Domain d = Domain::box(Lb, Lb, Lb);
  std::vector<Vec3> seeds = random_seeds(d, 2000, 3);
  const Vec3 pin(0.0, 0.0, 0.5 * Lb - 1e-5);
  int k = 0;
  for (int i = 1; i < (int) seeds.size(); i++)
    if ((seeds[i] - pin).norm() < (seeds[k] - pin).norm()) k = i;
  seeds[k] = pin;
  TessellateOptions o;
  o.lloyd = 10;
  o.pinned = {k};
  const Tessellation T = tessellate(d, seeds, o);
  EXPECT_EQ(T.seeds[k], pin);    // exactly
  int moved = 0;
  for (int i = 0; i < (int) seeds.size(); i++)
    if (i != k && (T.seeds[i] - seeds[i]).norm() > 1e-4) moved++;
  EXPECT_GT(moved, 1900);
  // the pinned cell: its nucleus inside it, its top face through (nearly) the nucleus,
  // so about half a mean cell, roughly centred on the axis
  const ConvexPolyhedron &c = T.cells[k];
  EXPECT_GT(c.inscribed_radius(pin), 0.0);
  const MassProperties mp = c.mass_properties();
  const double V = mp.volume;
  const Vec3 x = mp.centroid;
  const double vmean = Lb * Lb * Lb / seeds.size();
  EXPECT_GT(V, 0.2 * vmean);
  EXPECT_LT(V, 0.9 * vmean);
  EXPECT_LT(std::hypot(x(0), x(1)), 0.5 * std::cbrt(vmean));
  // without the pin the same seeds relax away from the point
  TessellateOptions o2;
  o2.lloyd = 10;
  const Tessellation T2 = tessellate(d, seeds, o2);
  EXPECT_GT((T2.seeds[k] - pin).norm(), 1e-4);
  o.pinned = {(int) seeds.size()};
  EXPECT_THROW(tessellate(d, seeds, o), std::runtime_error);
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

TEST(Voronoi, GradeErrors)
{
  const Domain d = Domain::box(0.1, 0.1, 0.1);
  Grading g;
  g.p = Vec3(0, 0, 0.05);    // the centre of the top face: allowed
  g.r0 = 0.01;
  g.ratio = 3.0;
  EXPECT_NO_THROW(check_grading(d, g));
  g.p = Vec3(0.05, 0.05, 0.05);    // a corner
  EXPECT_NO_THROW(check_grading(d, g));
  auto message = [&](Grading b) {
    try {
      check_grading(d, b);
    } catch (const std::runtime_error &e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Grading b = g;
  b.r0 = 0.0;
  EXPECT_NE(message(b).find("R0 must be positive"), std::string::npos);
  b.r0 = -0.01;
  EXPECT_NE(message(b).find("R0 must be positive"), std::string::npos);
  b = g;
  b.ratio = 0.5;
  EXPECT_NE(message(b).find("RATIO must be at least 1"), std::string::npos);
  b.ratio = NAN;
  EXPECT_NE(message(b).find("RATIO must be at least 1"), std::string::npos);
  b = g;
  b.growth = 1.0;
  EXPECT_NE(message(b).find("GROWTH must be greater than 1"), std::string::npos);
  b = g;
  b.p = Vec3(0, 0, 0.0501);    // 0.1 mm above the top face
  EXPECT_NE(message(b).find("lies outside the specimen"), std::string::npos);
  // a cylinder: on its side (outside the equal-area prism at a face centre) is
  // accepted, beyond it not
  const Domain c = Domain::cylinder(0.05, 0.1);
  b = g;
  b.p = Vec3(0.025, 0, 0);
  EXPECT_NO_THROW(check_grading(c, b));
  b.p = Vec3(0.0, 0.0251, 0);
  EXPECT_THROW(check_grading(c, b), std::runtime_error);
  b.p = Vec3(0.0, 0.0, 0.0501);
  EXPECT_THROW(check_grading(c, b), std::runtime_error);
  // a field that rejection sampling cannot fill in reasonable time is refused
  // at once, not looped on: 10 um grains within 0.1 mm, 10 mm elsewhere (an
  // acceptance rate ~ 1e-8 in the cube)
  b = g;
  b.r0 = 1e-4;
  b.ratio = 1000.0;
  b.s0 = 1e-5;
  try {
    graded_seeds(d, b, 1000, 1);
    ADD_FAILURE() << "graded_seeds did not throw";
  } catch (const std::runtime_error &e) {
    EXPECT_NE(std::string(e.what()).find("limit 2e9"), std::string::npos) << e.what();
  }
  b.s0 = 0.0;    // no s0
  EXPECT_THROW(graded_seeds(d, b, 10, 1), std::runtime_error);
  b = g;
  b.p = Vec3(1, 0, 0);
  b.s0 = 0.003;
  EXPECT_THROW(graded_seeds(d, b, 10, 1), std::runtime_error);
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

/* ---------------------------------------------------------------------- */
// graded specimens (--grade)

namespace {

// a 0.1 m cube graded towards the centre of its top face (a point load): s0 =
// 3 mm within 20 mm, growing by 1.2 per grain up to 3 s0 = 9 mm (from r = 50 mm)
struct GradedCase {
  Domain d = Domain::box(0.1, 0.1, 0.1);
  Grading g;
  std::vector<Vec3> seeds;
};

const GradedCase &graded_case()
{
  static const GradedCase C = [] {
    GradedCase c;
    c.g.p = Vec3(0, 0, 0.05);
    c.g.r0 = 0.02;
    c.g.ratio = 3.0;
    c.g.growth = 1.2;
    c.g.s0 = 0.003;
    c.seeds = graded_seeds(c.d, c.g, (int) std::round(graded_count(c.d, c.g)), 11);
    return c;
  }();
  return C;
}

// the graded case after `lloyd` iterations weighted by 1/s^exponent (0: unweighted)
const Tessellation &graded(int lloyd, double exponent)
{
  static std::map<std::pair<int, double>, Tessellation> cache;
  auto it = cache.find({lloyd, exponent});
  if (it != cache.end()) return it->second;
  const GradedCase &c = graded_case();
  TessellateOptions o;
  o.lloyd = lloyd;
  if (exponent > 0.0) {
    o.grading = c.g;
    o.grading.lloyd_exponent = exponent;
  }
  return cache[{lloyd, exponent}] = tessellate(c.d, c.seeds, o);
}

struct Profile {
  double v_near = 0.0, v_far = 0.0;    // mean grain volume within r0, beyond r_cap + ratio s0
  int n_near = 0, n_far = 0;
  double rms_bins = 0.0;    // RMS over distance bins of ln(mean volume / mean s^3)
  double rms_grain = 0.0;   // RMS over the grains of ln(volume / s(centroid)^3)
};

Profile profile(const Tessellation &T, const Grading &g)
{
  Profile P;
  const int nb = 8;
  const double rmax = 0.1;    // the bottom of the cube below the point
  std::vector<double> bv(nb, 0.0), bs(nb, 0.0);
  std::vector<int> bn(nb, 0);
  double e2 = 0.0;
  for (const auto &c : T.cells) {
    const MassProperties mp = c.mass_properties();
    const double r = (mp.centroid - g.p).norm(), s = g.size(mp.centroid);
    if (r < g.r0) {
      P.v_near += mp.volume;
      P.n_near++;
    } else if (r > g.r_cap() + g.ratio * g.s0) {
      P.v_far += mp.volume;
      P.n_far++;
    }
    const int b = std::min(nb - 1, (int) (r / rmax * nb));
    bv[b] += mp.volume;
    bs[b] += s * s * s;
    bn[b]++;
    e2 += std::pow(std::log(mp.volume / (s * s * s)), 2);
  }
  P.v_near /= P.n_near;
  P.v_far /= P.n_far;
  P.rms_grain = std::sqrt(e2 / T.cells.size());
  int used = 0;
  for (int b = 0; b < nb; b++)
    if (bn[b] >= 20) {
      P.rms_bins += std::pow(std::log(bv[b] / bs[b]), 2);
      used++;
    }
  P.rms_bins = std::sqrt(P.rms_bins / used);
  return P;
}

}    // namespace

TEST(Voronoi, GradingSizeLaw)
{
  Grading g;
  g.p = Vec3(0.01, 0.0, 0.05);
  g.r0 = 0.02;
  g.ratio = 4.0;
  g.growth = 1.25;
  g.s0 = 0.002;
  EXPECT_TRUE(g.active());
  EXPECT_FALSE(Grading().active());
  // r_cap: s0 + 0.25 (r - r0) = 4 s0 at r - r0 = 3 s0 / 0.25 = 12 s0 = 24 mm
  EXPECT_NEAR(g.r_cap(), 0.044, 1e-15);
  const Vec3 e = Vec3(1, 2, -2) / 3.0;
  for (double r : {0.0, 0.01, 0.02, 0.03, 0.044, 0.05, 0.2}) {
    const Vec3 x = g.p + r * e;
    const double want = r <= 0.02 ? 0.002 : std::min(0.008, 0.002 + 0.25 * (r - 0.02));
    EXPECT_NEAR(g.size(x), want, 1e-15) << r;
    EXPECT_NEAR(g.lloyd_weight(x), std::pow(0.002 / want, 5), 1e-13) << r;
  }
  // a geometric progression of sizes: grain k (size s0 g^k) starts at s0 (g^k - 1)/(g - 1)
  double r = g.r0, s = g.s0;
  for (int k = 0; k < 6; k++) {
    EXPECT_NEAR(g.size(g.p + r * e), std::min(s, 4 * g.s0), 1e-15) << k;
    r += s;
    s *= g.growth;
  }
}

TEST(Voronoi, GradedCountIntegral)
{
  // (1) the point at the centre of a 0.2 m cube, r_cap = 44 mm inside it: the
  // count is a radial integral plus the coarse rest, here by Simpson's rule
  // (independent of the closed form and of the direction lattice)
  Grading g;
  g.p = Vec3(0, 0, 0);
  g.r0 = 0.02;
  g.ratio = 4.0;
  g.growth = 1.25;
  g.s0 = 0.002;
  const Domain big = Domain::box(0.2, 0.2, 0.2);
  const double rc = g.r_cap(), sm = g.ratio * g.s0;
  double I = 0.0;
  const int m = 20000;
  for (int k = 0; k <= m; k++) {
    const double r = rc * k / m, s = g.size(Vec3(r, 0, 0));
    I += (k == 0 || k == m ? 1 : (k % 2 ? 4 : 2)) * 4 * M_PI * r * r / (s * s * s);
  }
  I *= rc / m / 3.0;
  const double want = I + (0.008 - 4.0 / 3.0 * M_PI * rc * rc * rc) / (sm * sm * sm);
  const double got = graded_count(big, g);
  std::printf("[ graded count ] centred: %.6f, Simpson %.6f (rel. %.2e)\n", got, want, got / want - 1);
  EXPECT_NEAR(got, want, 2e-4 * want);

  // (2) the point at the centre of the top face of a 0.1 m cube: a midpoint
  // rule on a 240^3 grid
  const Domain cube = Domain::box(0.1, 0.1, 0.1);
  g.p = Vec3(0, 0, 0.05);
  const int n = 240;
  const double h = 0.1 / n;
  double S = 0.0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int k = 0; k < n; k++) {
        const double s = g.size(Vec3(-0.05 + (i + 0.5) * h, -0.05 + (j + 0.5) * h, -0.05 + (k + 0.5) * h));
        S += 1.0 / (s * s * s);
      }
  S *= h * h * h;
  const double got2 = graded_count(cube, g);
  std::printf("[ graded count ] top face: %.6f, grid %.6f (rel. %.2e)\n", got2, S, got2 / S - 1);
  EXPECT_NEAR(got2, S, 1e-3 * S);

  // (3) uniform limits: RATIO 1, or R0 beyond the specimen: V / s0^3 (the rule
  // is normalised to the exact volume)
  Grading u = g;
  u.ratio = 1.0;
  EXPECT_NEAR(graded_count(cube, u), 1e-3 / 8e-9, 1e-11 * 1e-3 / 8e-9);
  u = g;
  u.r0 = 0.2;
  EXPECT_NEAR(graded_count(cube, u), 1e-3 / 8e-9, 1e-11 * 1e-3 / 8e-9);
  // a cylinder with the point on its side (just outside the equal-area prism)
  const Domain cyl = Domain::cylinder(0.05, 0.025, 64);
  u.p = Vec3(0.025, 0, 0);
  u.r0 = 0.01;
  EXPECT_NO_THROW(check_grading(cyl, u));
  u.ratio = 1.0;
  EXPECT_NEAR(graded_count(cyl, u), cyl.polyhedron_volume() / 8e-9, 1e-11 * cyl.polyhedron_volume() / 8e-9);

  // (4) graded_s0 inverts graded_count
  for (double N : {500.0, 3000.0, 1e5}) {
    Grading q = g;
    q.s0 = graded_s0(cube, g, N);
    EXPECT_NEAR(graded_count(cube, q), N, 1e-9 * N);
    EXPECT_GT(q.s0, std::cbrt(1e-3 / N) / g.ratio);
    EXPECT_LT(q.s0, std::cbrt(1e-3 / N));
  }
}

TEST(Voronoi, GradedSeedsDensity)
{
  // the seeds follow 1/s^3: their counts in the fine half-ball, the
  // transition and the coarse rest are the integrals of 1/s^3 there, to 4
  // Poisson standard deviations (a binomial split of n: sd <= sqrt(n_zone))
  const GradedCase &c = graded_case();
  const int n = c.seeds.size();
  EXPECT_EQ(n, (int) std::round(graded_count(c.d, c.g)));
  // expected: fine zone = half ball (R0 = 20 mm < 50 mm to the other faces)
  const double want_near = 2.0 / 3.0 * M_PI * std::pow(c.g.r0 / c.g.s0, 3);
  int near = 0, far = 0;
  for (const Vec3 &x : c.seeds) {
    EXPECT_TRUE(c.d.inside(x));
    const double r = (x - c.g.p).norm();
    if (r < c.g.r0) near++;
    if (r > c.g.r_cap()) far++;
  }
  // coarse rest: the cube minus the ball of r_cap (50 mm: it reaches the
  // side faces only at single points) = 1e-3 - 2/3 pi r_cap^3, at 1/(3 s0)^3
  const double rc = c.g.r_cap(), sm = c.g.ratio * c.g.s0;
  const double want_far = (1e-3 - 2.0 / 3.0 * M_PI * rc * rc * rc) / (sm * sm * sm);
  std::printf("[ graded seeds ] %d seeds: %d within R0 (expected %.1f), %d beyond r_cap (expected "
              "%.1f)\n",
              n, near, want_near, far, want_far);
  EXPECT_NEAR(near, want_near, 4 * std::sqrt(want_near));
  EXPECT_NEAR(far, want_far, 4 * std::sqrt(want_far));
  // reproducible, and a different stream from random_seeds
  EXPECT_EQ(graded_seeds(c.d, c.g, 100, 11)[57], c.seeds[57]);
  EXPECT_NE(random_seeds(c.d, 100, 11)[57], c.seeds[57]);
}

TEST(Voronoi, GradedTessellation)
{
  // the weighted-Lloyd tessellation (10 iterations, as the tool's default)
  const GradedCase &c = graded_case();
  const Tessellation &T = graded(10, 5.0);
  double V = 0.0;
  for (const auto &cell : T.cells) {
    const double v = cell.mass_properties().volume;
    EXPECT_GT(v, 0.0);
    V += v;
  }
  EXPECT_NEAR(V, 1e-3, 1e-10 * 1e-3);
  EXPECT_GT(check_facets_match(T, "graded"), 20000);
  for (const auto &cell : T.cells)
    for (const auto &f : cell.faces) EXPECT_TRUE(f.tag > 0 || (f.tag >= -6 && f.tag <= -1));

  // s is the cube root of the mean grain volume (N = integral of 1/s^3).  A
  // Voronoi cell is on average the volume per seed 1/rho; the tolerance, a
  // factor 1.5 in volume (1.14 in size), covers the grains of the fine zone
  // that reach into the transition (the zone is ~4 grains across) and the
  // statistical scatter of the ~170 grains counted there
  const Profile P = profile(T, c.g);
  const double v0 = std::pow(c.g.s0, 3), vm = std::pow(c.g.ratio * c.g.s0, 3);
  std::printf("[ graded ] %zu grains: near %d grains, mean volume %.4g = %.3f s0^3; far %d grains, "
              "%.4g = %.3f (ratio s0)^3; far/near %.2f (target %.0f)\n",
              T.cells.size(), P.n_near, P.v_near, P.v_near / v0, P.n_far, P.v_far, P.v_far / vm,
              P.v_far / P.v_near, vm / v0);
  EXPECT_GT(P.n_near, 100);
  EXPECT_GT(P.n_far, 100);
  EXPECT_GT(P.v_near, v0 / 1.5);
  EXPECT_LT(P.v_near, v0 * 1.5);
  EXPECT_GT(P.v_far, vm / 1.5);
  EXPECT_LT(P.v_far, vm * 1.5);
  EXPECT_GT(P.v_far / P.v_near, vm / v0 / 1.5);
  EXPECT_LT(P.v_far / P.v_near, vm / v0 * 1.5);
}

TEST(Voronoi, GradedLloydKeepsProfile)
{
  // the same seeds, before Lloyd, after 10 iterations weighted by 1/s^5 (the
  // default), by 1/s^3 and unweighted.  The volume-vs-distance profile (mean
  // volume over mean s^3 in 8 distance bins of 12.5 mm) must get closer to
  // the target with 1/s^5 while the grains get regular; 1/s^3 and the plain
  // centroids flatten it (they converge to sizes ~ s^(3/5) and uniform; at
  // 40 iterations the far/near ratios are 25.4 for 1/s^5, 18.6 for 1/s^3)
  const GradedCase &c = graded_case();
  const double target = std::pow(c.g.ratio, 3);
  std::map<double, Profile> P;
  const Profile P0 = profile(graded(0, 0.0), c.g);
  for (double e : {5.0, 3.0, 0.0}) P[e] = profile(graded(10, e), c.g);
  for (auto k : {std::make_pair(0, P0), std::make_pair(5, P[5.0]), std::make_pair(3, P[3.0]),
                 std::make_pair(-1, P[0.0])})
    std::printf("[ graded %s%d ] far/near %.2f (target %.0f), near %.3f s0^3, RMS ln(V/s^3): bins "
                "%.3f, grains %.3f\n",
                k.first == 0 ? "no Lloyd " : (k.first < 0 ? "Lloyd unweighted " : "Lloyd weight 1/s^"),
                k.first < 0 ? 10 : k.first, k.second.v_far / k.second.v_near, target,
                k.second.v_near / std::pow(c.g.s0, 3), k.second.rms_bins, k.second.rms_grain);
  EXPECT_LT(P[5.0].rms_bins, P0.rms_bins);
  EXPECT_LT(P[5.0].rms_grain, 0.5 * P0.rms_grain);    // Poisson scatter (CV ~0.45) removed
  EXPECT_LT(P[5.0].rms_bins, P[3.0].rms_bins);
  EXPECT_LT(P[3.0].rms_bins, P[0.0].rms_bins);
  EXPECT_GT(P[5.0].v_far / P[5.0].v_near, 0.9 * P0.v_far / P0.v_near);
  EXPECT_GT(P[5.0].v_far / P[5.0].v_near, P[3.0].v_far / P[3.0].v_near);
  EXPECT_GT(P[3.0].v_far / P[3.0].v_near, P[0.0].v_far / P[0.0].v_near);
}

TEST(Voronoi, WeightedCentroid)
{
  Grading g;
  g.p = Vec3(0, 0, 0.05);
  g.r0 = 0.01;
  g.ratio = 5.0;
  g.growth = 1.3;
  g.s0 = 0.002;
  // a cube of edge 4 mm in the transition: its weighted centroid against a
  // 100^3 midpoint rule (error ~ h^2 |grad^2 w| / w ~ 1e-5 of the edge)
  const double a = 0.004;
  const Vec3 lo(0.003, 0.002, 0.03);
  const ConvexPolyhedron cube = ConvexPolyhedron::box(lo, lo + Vec3(a, a, a));
  double M = 0.0;
  const Vec3 c = weighted_centroid(cube, g, &M);
  const int n = 100;
  const double h = a / n;
  double Mb = 0.0;
  Vec3 Sb = Vec3::Zero();
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      for (int k = 0; k < n; k++) {
        const Vec3 x = lo + h * Vec3(i + 0.5, j + 0.5, k + 0.5);
        const double w = g.lloyd_weight(x);
        Mb += w;
        Sb += w * x;
      }
  const Vec3 cb = Sb / Mb;
  Mb *= h * h * h;
  const Vec3 c0 = cube.mass_properties().centroid;
  std::printf("[ weighted centroid ] shift %.4e m (edge %.0e), error %.3e of the edge, mass rel. %.2e\n",
              (cb - c0).norm(), a, (c - cb).norm() / a, M / Mb - 1);
  EXPECT_GT((cb - c0).norm(), 0.05 * a);    // a real shift, towards the point
  EXPECT_LT((cb - g.p).norm(), (c0 - g.p).norm());
  // 12 tetrahedra of a 4-point rule on a weight that varies by a factor 3.3
  // over the cube: 4e-4 of the edge, 0.4 % of the shift (a Voronoi cell has
  // ~50 tetrahedra)
  EXPECT_LT((c - cb).norm(), 1e-3 * a);
  EXPECT_LT((c - cb).norm(), 0.01 * (cb - c0).norm());
  EXPECT_NEAR(M, Mb, 1e-3 * Mb);
  // a uniform weight (RATIO 1, or the cube inside R0): the plain centroid and volume
  Grading u = g;
  u.ratio = 1.0;
  EXPECT_LT((weighted_centroid(cube, u, &M) - c0).norm(), 1e-15);
  EXPECT_NEAR(M, a * a * a, 1e-15 * a * a * a);
  u = g;
  u.r0 = 0.1;
  EXPECT_LT((weighted_centroid(cube, u) - c0).norm(), 1e-15);
  // a regular tetrahedron with a weight linear in x (the point far away along
  // -x, in the transition: 1/s^-1 = s = s0 + k (r - r0), and r = x + D exactly
  // on the axis): the rule is exact for its mass against the analytic value
  // V s(centroid) for the cell's vertex loop
  Grading lin;
  lin.p = Vec3(0, 0, 0);
  lin.r0 = 0.001;
  lin.ratio = 1e9;
  lin.growth = 2.0;
  lin.s0 = 0.001;
  lin.lloyd_exponent = -1.0;    // weight s/s0: linear in r
  ConvexPolyhedron slab = ConvexPolyhedron::box(Vec3(0.01, -1e-7, -1e-7), Vec3(0.02, 1e-7, 1e-7));
  // a thin bar on the x axis: r = x to 1e-12 relative; mass = integral of
  // (s0 + (x - r0))/s0 over the bar = A [L (s0 - r0) + (x2^2 - x1^2)/2] / s0
  const double A = 4e-14, L = 0.01;
  const double Mw = A * (L * (0.001 - 0.001) + (0.02 * 0.02 - 0.01 * 0.01) / 2) / 0.001;
  const Vec3 cw = weighted_centroid(slab, lin, &M);
  // centroid: integral x w / integral w = (x2^3 - x1^3)/3 / ((x2^2 - x1^2)/2)
  const double xw = (8e-6 - 1e-6) / 3.0 / ((4e-4 - 1e-4) / 2.0);
  EXPECT_NEAR(M, Mw, 1e-9 * Mw);
  EXPECT_NEAR(cw[0], xw, 1e-11);
  EXPECT_GT(cw[0], 0.015 + 1e-4);    // heavier towards +x (larger s), as it should
}

/* ---------------------------------------------------------------------- */
// periodic boxes (--periodic)

namespace {

Domain periodic_box(double lx, double ly, double lz, const char *dims)
{
  Domain d = Domain::box(lx, ly, lz);
  for (const char *c = dims; *c; c++) d.periodic[*c - 'x'] = true;
  return d;
}

const Tessellation &periodic600()
{
  static const Tessellation T = [] {
    const Domain d = periodic_box(0.03, 0.012, 0.01, "xyz");
    TessellateOptions o;
    o.lloyd = 3;
    return tessellate(d, random_seeds(d, 600, 11), o);
  }();
  return T;
}

}    // namespace

TEST(Voronoi, PeriodicCellsTileThePeriod)
{
  const Tessellation &T = periodic600();
  const Domain &d = T.domain;
  double V = 0.0;
  for (const auto &c : T.cells) {
    const MassProperties mp = c.mass_properties();
    V += mp.volume;
    // every grain (its centroid) lies in the box; no face is a surface
    for (int k = 0; k < 3; k++) {
      EXPECT_GE(mp.centroid[k], -0.5 * d.L[k]);
      EXPECT_LT(mp.centroid[k], 0.5 * d.L[k]);
    }
    for (const auto &f : c.faces) EXPECT_GT(f.tag, 0);
  }
  EXPECT_NEAR(V, d.exact_volume(), 1e-10 * d.exact_volume());
  EXPECT_EQ(T.stats.dropped_unmatched, 0);

  // facets match across the boundary up to one period: same area, opposite
  // normal, centroids one lattice vector apart, on the bisector of the nuclei
  // (minimum image), and the nucleus distance h is the minimum-image one
  const double amean = mean_interior_area(T);
  int across = 0, checked = 0;
  for (int i = 0; i < (int) T.cells.size(); i++)
    for (int f = 0; f < (int) T.cells[i].faces.size(); f++) {
      const int j = T.cells[i].faces[f].tag - 1;
      const int g = find_face(T.cells[j], i + 1);
      ASSERT_GE(g, 0) << "face " << i + 1 << "|" << j + 1 << " missing on grain " << j + 1;
      const FacetProperties a = T.cells[i].facet(f), b = T.cells[j].facet(g);
      EXPECT_NEAR(a.area, b.area, 1e-12 * amean);
      EXPECT_LT((a.area * a.normal + b.area * b.normal).norm(), 1e-12 * amean);
      const Vec3 dc = b.centroid - a.centroid;
      EXPECT_LT(d.minimum_image(dc).norm(), 1e-12 * std::sqrt(amean));
      if (dc.norm() > 0.25 * d.L.minCoeff()) across++;
      const Vec3 dn = d.minimum_image(T.seeds[j] - T.seeds[i]);
      EXPECT_NEAR((a.centroid - T.seeds[i]).norm(), (a.centroid - T.seeds[i] - dn).norm(),
                  1e-12 * std::sqrt(amean));
      EXPECT_NEAR(a.normal.dot(dn), dn.norm(), 1e-9 * dn.norm());
      checked++;
    }
  EXPECT_GT(across, 300);    // facets across the boundary are there, and matched
  std::printf("[ periodic 600 ] %d facet sides, %d across the boundary\n", checked, across);
}

TEST(Voronoi, PeriodicCellsMatchBruteForce)
{
  // cell i = the enlarged box clipped by the bisectors of ALL seeds and all
  // 26 images of every seed
  const Tessellation &T = periodic600();
  const Domain &d = T.domain;
  const int n = T.seeds.size();
  for (int i = 0; i < n; i += 29) {
    std::vector<Vec3> pts;
    std::vector<int> tags;
    for (int s = 0; s < 27; s++) {
      const Vec3 shift((s % 3 - 1) * d.L[0], (s / 3 % 3 - 1) * d.L[1], (s / 9 - 1) * d.L[2]);
      for (int j = 0; j < n; j++)
        if (j != i || s != 13) {
          pts.push_back(T.seeds[j] + shift);
          tags.push_back(j + 1);
        }
    }
    const Vec3 xi = T.seeds[i];
    expect_brute_force_cell(T, i, ConvexPolyhedron::box(xi - d.L, xi + d.L), pts, tags);
  }
}

TEST(Voronoi, PeriodicAlongSomeDirections)
{
  // periodic in y and z only: surface faces on the x faces of the box alone
  const Domain d = periodic_box(0.02, 0.01, 0.01, "yz");
  TessellateOptions o;
  o.lloyd = 2;
  const Tessellation T = tessellate(d, random_seeds(d, 300, 4), o);
  double V = 0.0, Ax = 0.0;
  for (const auto &c : T.cells) {
    V += c.mass_properties().volume;
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const std::int64_t t = c.faces[f].tag;
      EXPECT_TRUE(t > 0 || t == -1 || t == -2) << t;
      if (t < 0) Ax += c.facet(f).area;
    }
  }
  EXPECT_NEAR(V, d.exact_volume(), 1e-10 * d.exact_volume());
  EXPECT_NEAR(Ax, 2 * d.L[1] * d.L[2], 1e-10 * Ax);
}

TEST(Voronoi, PeriodicLatticeAndTooSmall)
{
  // a 4 x 3 x 3 periodic lattice: cubes with 6 neighbours each, 3 bonds per grain
  const double L = 0.01;
  TessellateOptions o;
  o.lloyd = 0;
  const Domain d = periodic_box(4 * L, 3 * L, 3 * L, "xyz");
  const Tessellation T = tessellate(d, lattice_seeds(d, 4, 3, 3), o);
  for (const auto &c : T.cells) {
    EXPECT_EQ(c.faces.size(), 6u);
    EXPECT_NEAR(c.mass_properties().volume, L * L * L, 1e-12 * L * L * L);
  }
  EXPECT_EQ(make_bonds(T).size(), 3u * 36u);
  const std::vector<Grain> gr = make_grains(T, GrainOptions());
  for (const Grain &g : gr)
    for (double h : g.h) EXPECT_NEAR(h, L, 1e-12 * L);
  // two grains across a period: each meets its neighbour twice, refused
  const Domain d2 = periodic_box(2 * L, 3 * L, 3 * L, "x");
  EXPECT_THROW(tessellate(d2, lattice_seeds(d2, 2, 3, 3), o), std::runtime_error);
}
