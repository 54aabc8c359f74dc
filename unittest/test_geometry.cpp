// Unit tests of the LDEM geometry kernel (src/LDEM/ldem_polyhedron.h):
// mass properties, clipping, facet properties, encoding, principal axes.

#include "ldem_polyhedron.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

using namespace LDEM;

namespace {

const double TOL = 1e-13;

Mat3 random_rotation(std::mt19937_64 &rng)
{
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  q.normalize();
  return q.toRotationMatrix();
}

ConvexPolyhedron transformed(const ConvexPolyhedron &p, const Mat3 &R, const Vec3 &t)
{
  ConvexPolyhedron q = p;
  for (Vec3 &v : q.verts) v = R * v + t;
  return q;
}

void expect_closed(const ConvexPolyhedron &p, double scale)
{
  EXPECT_LT(p.area_vector_sum().norm(), 1e-14 * scale * scale);
  for (int f = 0; f < (int) p.faces.size(); f++) {
    EXPECT_GE(p.faces[f].v.size(), 3u);
    EXPECT_GT(p.facet(f).area, 0.0);
  }
}

std::set<long> tags(const ConvexPolyhedron &p)
{
  std::set<long> s;
  for (const auto &f : p.faces) s.insert(f.tag);
  return s;
}

}    // namespace

/* ---------------------------------------------------------------------- */

TEST(Geometry, UnitCubeMassProperties)
{
  const ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_EQ(c.verts.size(), 8u);
  EXPECT_EQ(c.faces.size(), 6u);
  const MassProperties mp = c.mass_properties();
  EXPECT_NEAR(mp.volume, 1.0, TOL);
  EXPECT_LT((mp.centroid - Vec3(0.5, 0.5, 0.5)).norm(), TOL);
  EXPECT_LT((mp.inertia - Mat3::Identity() / 6.0).norm(), TOL);
  expect_closed(c, 1.0);
  EXPECT_NEAR(c.inscribed_radius(Vec3(0.5, 0.5, 0.5)), 0.5, TOL);
  EXPECT_NEAR(c.inscribed_radius(Vec3(0.2, 0.5, 0.5)), 0.2, TOL);
  EXPECT_NEAR(c.max_distance(Vec3(0.5, 0.5, 0.5)), 0.5 * std::sqrt(3.0), TOL);
}

TEST(Geometry, BoxFaceTagsAndNormals)
{
  const ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(-1, -2, -3), Vec3(1, 2, 3));
  for (int f = 0; f < 6; f++) {
    const FacetProperties fp = c.facet(f);
    const int tag = -(int) c.faces[f].tag;    // 1..6
    ASSERT_GE(tag, 1);
    ASSERT_LE(tag, 6);
    Vec3 e = Vec3::Zero();
    e[(tag - 1) / 2] = (tag % 2) ? -1.0 : 1.0;
    EXPECT_LT((fp.normal - e).norm(), TOL) << "face tag " << -tag;
  }
}

TEST(Geometry, BoxInertiaAnalyticRotated)
{
  const double a = 2.0, b = 3.0, c = 5.0;
  const ConvexPolyhedron box = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(a, b, c));
  const double V = a * b * c;
  const Mat3 I0 = (Vec3(b * b + c * c, a * a + c * c, a * a + b * b) * V / 12.0).asDiagonal();
  const MassProperties mp = box.mass_properties();
  EXPECT_NEAR(mp.volume, V, 1e-13 * V);
  EXPECT_LT((mp.centroid - Vec3(a, b, c) / 2).norm(), 1e-13 * c);
  EXPECT_LT((mp.inertia - I0).norm(), 1e-13 * I0.norm());

  std::mt19937_64 rng(7);
  const Mat3 R = random_rotation(rng);
  const Vec3 t(0.3, -4.0, 11.0);
  const MassProperties mq = transformed(box, R, t).mass_properties();
  EXPECT_NEAR(mq.volume, V, 1e-12 * V);
  EXPECT_LT((mq.centroid - (R * Vec3(a, b, c) / 2 + t)).norm(), 1e-12 * c);
  EXPECT_LT((mq.inertia - R * I0 * R.transpose()).norm(), 1e-12 * I0.norm());
  // principal moments recover the analytic ones
  const PrincipalAxes pa = principal_axes(mq.inertia);
  std::vector<double> m0 = {I0(0, 0), I0(1, 1), I0(2, 2)};
  std::sort(m0.begin(), m0.end());
  for (int k = 0; k < 3; k++) EXPECT_NEAR(pa.moments[k], m0[k], 1e-12 * m0[2]);
}

TEST(Geometry, PrismVolume)
{
  const int M = 64;
  const double rc = 0.7, h = 2.0;
  const ConvexPolyhedron p = ConvexPolyhedron::prism(0.1, -0.2, rc, -1.0, 1.0, M);
  const double V = 0.5 * M * rc * rc * std::sin(2 * M_PI / M) * h;
  const MassProperties mp = p.mass_properties();
  EXPECT_NEAR(mp.volume, V, 1e-13 * V);
  EXPECT_LT((mp.centroid - Vec3(0.1, -0.2, 0.0)).norm(), 1e-13);
  expect_closed(p, 1.0);
  EXPECT_EQ(p.faces.size(), (size_t) M + 2);
  // the apothem is the inscribed radius in the plane
  EXPECT_NEAR(p.inscribed_radius(Vec3(0.1, -0.2, 0.0)), rc * std::cos(M_PI / M), 1e-14);
}

/* ---------------------------------------------------------------------- */

TEST(Geometry, ClipCubeAxisPlane)
{
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_TRUE(c.clip(Vec3(1, 0, 0), 0.3, 7, 1e-12));
  EXPECT_EQ(c.verts.size(), 8u);
  EXPECT_EQ(c.faces.size(), 6u);
  EXPECT_NEAR(c.mass_properties().volume, 0.3, TOL);
  EXPECT_LT((c.mass_properties().centroid - Vec3(0.15, 0.5, 0.5)).norm(), TOL);
  EXPECT_EQ(tags(c), (std::set<long>{-1, -3, -4, -5, -6, 7}));
  for (int f = 0; f < (int) c.faces.size(); f++)
    if (c.faces[f].tag == 7) {
      const FacetProperties fp = c.facet(f);
      EXPECT_NEAR(fp.area, 1.0, TOL);
      EXPECT_LT((fp.normal - Vec3(1, 0, 0)).norm(), TOL);
      EXPECT_LT((fp.centroid - Vec3(0.3, 0.5, 0.5)).norm(), TOL);
    }
  expect_closed(c, 1.0);
}

TEST(Geometry, ClipCubeCorner)
{
  // cut off the corner (1,1,1) with a tetrahedron of legs 0.5
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const Vec3 n = Vec3(1, 1, 1).normalized();
  EXPECT_TRUE(c.clip(n, 2.5 / std::sqrt(3.0), 9, 1e-12));
  EXPECT_NEAR(c.mass_properties().volume, 1.0 - 0.125 / 6.0, TOL);
  EXPECT_EQ(c.verts.size(), 10u);
  EXPECT_EQ(c.faces.size(), 7u);
  for (int f = 0; f < (int) c.faces.size(); f++)
    if (c.faces[f].tag == 9) {
      EXPECT_EQ(c.faces[f].v.size(), 3u);
      const FacetProperties fp = c.facet(f);
      EXPECT_NEAR(fp.area, std::sqrt(3.0) / 4.0 * 0.5, TOL);    // equilateral, side 0.5 sqrt2
      EXPECT_LT((fp.normal - n).norm(), TOL);
    }
  expect_closed(c, 1.0);
}

TEST(Geometry, ClipThroughVerticesNoSliver)
{
  // the plane x+y+z = 1 passes through three vertices: a tetrahedron remains
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_TRUE(c.clip(Vec3(1, 1, 1).normalized(), 1.0 / std::sqrt(3.0), 5, 1e-12));
  EXPECT_EQ(c.verts.size(), 4u);
  EXPECT_EQ(c.faces.size(), 4u);
  EXPECT_NEAR(c.mass_properties().volume, 1.0 / 6.0, TOL);
  EXPECT_EQ(tags(c), (std::set<long>{-1, -3, -5, 5}));
  for (const auto &f : c.faces) EXPECT_EQ(f.v.size(), 3u);
  expect_closed(c, 1.0);

  // the same with the vertices 1e-14 off the plane (inside eps)
  ConvexPolyhedron d = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_TRUE(d.clip(Vec3(1, 1, 1).normalized(), 1.0 / std::sqrt(3.0) + 1e-14, 5, 1e-12));
  EXPECT_EQ(d.verts.size(), 4u);
  EXPECT_EQ(d.faces.size(), 4u);
  expect_closed(d, 1.0);
}

TEST(Geometry, ClipThroughEdgeNoSliver)
{
  // x + y <= 1 passes through the edges (1,0,z) and (0,1,z): a triangular prism
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_TRUE(c.clip(Vec3(1, 1, 0).normalized(), 1.0 / std::sqrt(2.0), 3, 1e-12));
  EXPECT_EQ(c.verts.size(), 6u);
  EXPECT_EQ(c.faces.size(), 5u);
  EXPECT_NEAR(c.mass_properties().volume, 0.5, TOL);
  EXPECT_EQ(tags(c), (std::set<long>{-1, -3, -5, -6, 3}));
  expect_closed(c, 1.0);
  // a plane touching the cube along an edge only does not change it
  ConvexPolyhedron d = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_FALSE(d.clip(Vec3(1, 1, 0).normalized(), std::sqrt(2.0), 3, 1e-12));
  EXPECT_EQ(d.faces.size(), 6u);
}

TEST(Geometry, ClipNoChangeAndEmpty)
{
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_FALSE(c.clip(Vec3(1, 0, 0), 1.0, 4, 1e-12));            // a face plane
  EXPECT_FALSE(c.clip(Vec3(1, 0, 0), 1.0 - 1e-14, 4, 1e-12));    // within eps
  EXPECT_FALSE(c.clip(Vec3(0, 1, 0), 2.0, 4, 1e-12));
  EXPECT_EQ(c.faces.size(), 6u);
  EXPECT_EQ(tags(c), (std::set<long>{-1, -2, -3, -4, -5, -6}));
  EXPECT_TRUE(c.clip(Vec3(0, 0, 1), -0.1, 4, 1e-12));
  EXPECT_TRUE(c.empty());
  EXPECT_EQ(c.verts.size(), 0u);
}

TEST(Geometry, ClipSequenceRandomPlanes)
{
  // many random cuts through the centre region: always closed, convex, positive
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 50; trial++) {
    ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(-1, -1, -1), Vec3(1, 1, 1));
    for (int k = 0; k < 20; k++) {
      Vec3 n(N(rng), N(rng), N(rng));
      n.normalize();
      c.clip(n, 0.3 + 0.5 * std::abs(N(rng)), k + 1, 1e-12);
    }
    ASSERT_FALSE(c.empty());
    expect_closed(c, 1.0);
    const MassProperties mp = c.mass_properties();
    EXPECT_GT(mp.volume, 0.0);
    EXPECT_GT(c.inscribed_radius(mp.centroid), 0.0);
    // Euler: V - E + F = 2
    int e = 0;
    for (const auto &f : c.faces) e += f.v.size();
    EXPECT_EQ((int) c.verts.size() - e / 2 + (int) c.faces.size(), 2);
  }
}

/* ---------------------------------------------------------------------- */

TEST(Geometry, PolygonRectangle)
{
  const double a = 4.0, b = 2.0;    // long side along x
  const std::vector<Vec3> loop = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, b, 0), Vec3(0, b, 0)};
  const FacetProperties fp = polygon_properties(loop);
  EXPECT_NEAR(fp.area, a * b, TOL);
  EXPECT_LT((fp.centroid - Vec3(a / 2, b / 2, 0)).norm(), TOL);
  EXPECT_LT((fp.normal - Vec3(0, 0, 1)).norm(), TOL);
  EXPECT_NEAR(fp.Jss, b * a * a * a / 12.0, 1e-13 * fp.Jss);
  EXPECT_NEAR(fp.Jtt, a * b * b * b / 12.0, 1e-13 * fp.Jss);
  EXPECT_NEAR(fp.Jst, 0.0, 1e-13 * fp.Jss);
  EXPECT_LT((fp.s - Vec3(1, 0, 0)).norm(), TOL);
  EXPECT_LT((fp.t - Vec3(0, 1, 0)).norm(), TOL);
  EXPECT_LT((fp.s.cross(fp.t) - fp.normal).norm(), TOL);

  // the same rectangle rotated and moved: same moments, frame rotated
  std::mt19937_64 rng(11);
  const Mat3 R = random_rotation(rng);
  const Vec3 t(1.0, 2.0, -3.0);
  std::vector<Vec3> rl;
  for (const Vec3 &p : loop) rl.push_back(R * p + t);
  const FacetProperties fq = polygon_properties(rl);
  EXPECT_NEAR(fq.area, a * b, 1e-12);
  EXPECT_LT((fq.centroid - (R * fp.centroid + t)).norm(), 1e-12);
  EXPECT_LT((fq.normal - R * fp.normal).norm(), 1e-12);
  EXPECT_NEAR(fq.Jss, fp.Jss, 1e-12 * fp.Jss);
  EXPECT_NEAR(fq.Jtt, fp.Jtt, 1e-12 * fp.Jss);
  EXPECT_NEAR(fq.Jst, 0.0, 1e-12 * fp.Jss);
  EXPECT_LT(std::min((fq.s - R * fp.s).norm(), (fq.s + R * fp.s).norm()), 1e-12);
  EXPECT_LT((fq.s.cross(fq.t) - fq.normal).norm(), 1e-12);

  // clockwise: the normal flips, the frame stays right-handed
  const std::vector<Vec3> cw(loop.rbegin(), loop.rend());
  const FacetProperties fr = polygon_properties(cw);
  EXPECT_LT((fr.normal - Vec3(0, 0, -1)).norm(), TOL);
  EXPECT_LT((fr.s.cross(fr.t) - fr.normal).norm(), TOL);
  EXPECT_NEAR(fr.Jss, fp.Jss, 1e-13 * fp.Jss);
}

TEST(Geometry, PolygonTriangle)
{
  // right triangle with legs b (x) and h (y)
  const double b = 3.0, h = 1.0;
  const std::vector<Vec3> loop = {Vec3(0, 0, 1), Vec3(b, 0, 1), Vec3(0, h, 1)};
  const FacetProperties fp = polygon_properties(loop);
  EXPECT_NEAR(fp.area, 0.5 * b * h, TOL);
  EXPECT_LT((fp.centroid - Vec3(b / 3, h / 3, 1)).norm(), TOL);
  EXPECT_LT((fp.normal - Vec3(0, 0, 1)).norm(), TOL);
  // second moments about the centroid in the x, y frame
  const double Ixx = h * b * b * b / 36.0, Iyy = b * h * h * h / 36.0, Ixy = -b * b * h * h / 72.0;
  // principal values
  const double m = 0.5 * (Ixx + Iyy), r = std::sqrt(0.25 * (Ixx - Iyy) * (Ixx - Iyy) + Ixy * Ixy);
  EXPECT_NEAR(fp.Jss, m + r, 1e-13 * (m + r));
  EXPECT_NEAR(fp.Jtt, m - r, 1e-13 * (m + r));
  EXPECT_NEAR(fp.Jst, 0.0, 1e-13 * (m + r));
  // s is the eigenvector of the larger moment of [[Ixx, Ixy], [Ixy, Iyy]]
  const Vec3 Js(Ixx * fp.s[0] + Ixy * fp.s[1], Ixy * fp.s[0] + Iyy * fp.s[1], 0.0);
  EXPECT_LT((Js - (m + r) * fp.s).norm(), 1e-12);
  EXPECT_NEAR(fp.s.norm(), 1.0, TOL);
  EXPECT_NEAR(fp.s.dot(fp.normal), 0.0, TOL);
  EXPECT_LT((fp.s.cross(fp.t) - fp.normal).norm(), TOL);
  // a different starting vertex gives the same facet
  const FacetProperties fq = polygon_properties({loop[1], loop[2], loop[0]});
  EXPECT_NEAR(fq.Jss, fp.Jss, 1e-13 * fp.Jss);
  EXPECT_NEAR(fq.Jtt, fp.Jtt, 1e-13 * fp.Jss);
  EXPECT_LT((fq.s - fp.s).norm(), 1e-12);
  EXPECT_LT((fq.centroid - fp.centroid).norm(), TOL);
}

TEST(Geometry, PolygonDegenerate)
{
  EXPECT_EQ(polygon_properties({Vec3(0, 0, 0), Vec3(1, 0, 0)}).area, 0.0);
  EXPECT_EQ(polygon_properties({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)}).area, 0.0);
}

/* ---------------------------------------------------------------------- */

TEST(Geometry, EncodeDecodeRoundTrip)
{
  ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 2, 3));
  c.clip(Vec3(1, 1, 1).normalized(), 1.5, 123456789012LL, 1e-12);
  std::vector<double> buf;
  c.encode(buf);
  EXPECT_EQ((int) buf.size(), c.encoded_size());
  ConvexPolyhedron d;
  ASSERT_TRUE(d.decode(buf.data(), buf.size()));
  ASSERT_EQ(d.verts.size(), c.verts.size());
  ASSERT_EQ(d.faces.size(), c.faces.size());
  for (size_t i = 0; i < c.verts.size(); i++) EXPECT_EQ(d.verts[i], c.verts[i]);
  for (size_t f = 0; f < c.faces.size(); f++) {
    EXPECT_EQ(d.faces[f].tag, c.faces[f].tag);
    EXPECT_EQ(d.faces[f].v, c.faces[f].v);
  }
  // an empty polyhedron round-trips too
  ConvexPolyhedron e, e2;
  e.encode(buf);
  EXPECT_TRUE(e2.decode(buf.data(), buf.size()));
  EXPECT_TRUE(e2.empty());
}

TEST(Geometry, DecodeRejectsMalformed)
{
  const ConvexPolyhedron c = ConvexPolyhedron::box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  std::vector<double> good;
  c.encode(good);
  ConvexPolyhedron d;
  auto rejects = [&](std::vector<double> b) {
    const bool ok = d.decode(b.data(), b.size());
    return !ok && d.empty() && d.verts.empty();
  };
  EXPECT_FALSE(d.decode(nullptr, 0));
  EXPECT_TRUE(rejects({}));
  EXPECT_TRUE(rejects({8.0}));
  // truncated anywhere
  for (size_t n = 0; n < good.size(); n++)
    EXPECT_TRUE(rejects(std::vector<double>(good.begin(), good.begin() + n))) << "length " << n;
  // trailing data
  std::vector<double> b = good;
  b.push_back(0.0);
  EXPECT_TRUE(rejects(b));
  const int f0 = 2 + 3 * 8;    // first face: tag, nv, indices
  b = good;
  b[0] = -1;    // negative vertex count
  EXPECT_TRUE(rejects(b));
  b = good;
  b[0] = 1e300;    // absurd count (no undefined conversion)
  EXPECT_TRUE(rejects(b));
  b = good;
  b[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(rejects(b));
  b = good;
  b[1] = 7.5;    // non-integral face count
  EXPECT_TRUE(rejects(b));
  b = good;
  b[f0 + 1] = 2;    // a face with 2 vertices
  EXPECT_TRUE(rejects(b));
  b = good;
  b[f0 + 2] = 8;    // vertex index out of range
  EXPECT_TRUE(rejects(b));
  b = good;
  b[f0 + 2] = -1;
  EXPECT_TRUE(rejects(b));
  b = good;
  b[f0 + 2] = 0.5;    // non-integral index
  EXPECT_TRUE(rejects(b));
  b = good;
  b[f0] = std::numeric_limits<double>::infinity();    // tag
  EXPECT_TRUE(rejects(b));
  b = good;
  b[2] = std::numeric_limits<double>::quiet_NaN();    // a coordinate
  EXPECT_TRUE(rejects(b));
  // and the good buffer still decodes after all that
  EXPECT_TRUE(d.decode(good.data(), good.size()));
  EXPECT_EQ(d.faces.size(), 6u);
}

/* ---------------------------------------------------------------------- */

TEST(Geometry, PrincipalAxesQuaternionRoundTrip)
{
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 100; trial++) {
    const Mat3 R = random_rotation(rng);
    const Vec3 m(1.0, 2.5, 4.0);
    const Mat3 I = R * m.asDiagonal() * R.transpose();
    const PrincipalAxes pa = principal_axes(I);
    EXPECT_LT((pa.moments - m).norm(), 1e-12);
    EXPECT_NEAR(pa.R.determinant(), 1.0, 1e-12);
    EXPECT_LT((pa.R.transpose() * pa.R - Mat3::Identity()).norm(), 1e-12);
    EXPECT_LT((pa.R * pa.moments.asDiagonal() * pa.R.transpose() - I).norm(), 1e-12);
    // each principal axis is +- the original one
    for (int k = 0; k < 3; k++) EXPECT_NEAR(std::abs(pa.R.col(k).dot(R.col(k))), 1.0, 1e-12);
    double q[4];
    rotation_to_quat(pa.R, q);
    EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-14);
    EXPECT_GE(q[0], 0.0);
    EXPECT_LT((quat_to_rotation(q) - pa.R).norm(), 1e-13);
    // body -> lab: the body x axis maps onto the first principal axis
    EXPECT_LT((quat_to_rotation(q) * Vec3(1, 0, 0) - pa.R.col(0)).norm(), 1e-13);
  }
  // the identity
  double q[4];
  rotation_to_quat(Mat3::Identity(), q);
  EXPECT_NEAR(q[0], 1.0, 1e-15);
  EXPECT_NEAR(std::abs(q[1]) + std::abs(q[2]) + std::abs(q[3]), 0.0, 1e-15);
}

TEST(Geometry, NucleusFromFaces)
{
  // a cell whose faces lie at known distances from a point p: h_f = 2 dist(p, plane f)
  ConvexPolyhedron P = ConvexPolyhedron::box(Vec3(-1, -2, -0.5), Vec3(2, 1, 1.5));
  P.clip(Vec3(1, 1, 1).normalized(), 1.2, 7, 1e-12);
  const Vec3 p(0.3, -0.4, 0.2);
  std::vector<double> h;
  for (int f = 0; f < (int) P.faces.size(); f++) {
    const FacetProperties fp = P.facet(f);
    h.push_back(2.0 * fp.normal.dot(fp.centroid - p));
  }
  const Vec3 n = nucleus_from_faces(P, h);
  EXPECT_LT((n - p).norm(), 1e-13);
}
