// Grain split geometry (src/LDEM/ldem_split.h) and the bond-record operations a split
// needs (src/LDEM/ldem_record.h): children against the parent and against analytic boxes,
// cut facets against the whole facet, record transforms against the untransformed bond.
#include "ldem_polyhedron.h"
#include "ldem_rbsn.h"
#include "ldem_record.h"
#include "ldem_split.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace LDEM;

namespace {

// a random convex polyhedron about the origin: a box clipped by random planes, re-centred
ConvexPolyhedron random_cell(std::mt19937 &gen)
{
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ConvexPolyhedron p = ConvexPolyhedron::box(Vec3(-1.0, -0.8, -1.2), Vec3(1.1, 0.9, 1.0));
  for (int k = 0; k < 12; k++) {
    const Vec3 n = Vec3(u(gen), u(gen), u(gen)).normalized();
    p.clip(n, 0.6 + 0.3 * std::fabs(u(gen)), 100 + k, 1e-12);
  }
  const Vec3 c = p.mass_properties().centroid;
  for (Vec3 &v : p.verts) v -= c;
  return p;
}

Mat3 parent_frame_inertia(const SplitChild &c)
{
  return c.axes * c.moments.asDiagonal() * c.axes.transpose();
}

Mat3 parallel_axis(double V, const Vec3 &d)
{
  return V * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
}

}    // namespace

TEST(SplitGeometry, BoxHalvesAreAnalytic)
{
  // a 2 x 1 x 0.5 box cut by x = 0: two 1 x 1 x 0.5 boxes at x = -+0.5
  const ConvexPolyhedron box = ConvexPolyhedron::box(Vec3(-1, -0.5, -0.25), Vec3(1, 0.5, 0.25));
  const SplitGeometry g = split_polyhedron(box, Vec3(1, 0, 0), 1e-12);
  ASSERT_TRUE(g.ok);
  for (int k = 0; k < 2; k++) {
    const SplitChild &c = g.child[k];
    EXPECT_NEAR(c.volume, 0.5, 1e-15);
    EXPECT_NEAR(c.centroid[0], k == 0 ? -0.5 : 0.5, 1e-15);
    EXPECT_NEAR(c.centroid[1], 0.0, 1e-15);
    // box a x b x c: I = V/12 (b^2 + c^2, ...)
    Vec3 m = c.moments;
    std::sort(m.data(), m.data() + 3);
    const double V = 0.5;
    EXPECT_NEAR(m[0], V / 12 * (1.0 + 0.25), 1e-15);
    EXPECT_NEAR(m[1], V / 12 * (1.0 + 0.25), 1e-15);
    EXPECT_NEAR(m[2], V / 12 * (1.0 + 1.0), 1e-15);
    EXPECT_NEAR(c.inscribed, 0.25, 1e-15);
    EXPECT_EQ(c.origin[c.cap], -1);
    EXPECT_EQ((int) c.poly.faces.size(), 6);
    EXPECT_NEAR(c.face_parent[c.cap].area, 0.5, 1e-15);
    EXPECT_NEAR(c.face_parent[c.cap].normal[0], k == 0 ? 1.0 : -1.0, 1e-15);
  }
}

TEST(SplitGeometry, ChildrenRecombineToTheParent)
{
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; trial++) {
    const ConvexPolyhedron p = random_cell(gen);
    const MassProperties mp = p.mass_properties();
    const Vec3 a = Vec3(u(gen), u(gen), u(gen)).normalized();
    const SplitGeometry g = split_polyhedron(p, a, 1e-12);
    ASSERT_TRUE(g.ok) << trial;
    const double V = mp.volume, L = std::cbrt(V);
    const SplitChild &c0 = g.child[0], &c1 = g.child[1];
    EXPECT_NEAR(c0.volume + c1.volume, V, 1e-12 * V);
    // the children lie on their sides of the plane
    EXPECT_LT(a.dot(c0.centroid), 0.0);
    EXPECT_GT(a.dot(c1.centroid), 0.0);
    // first moments: the parent's centroid is the origin
    const Vec3 s1 = c0.volume * c0.centroid + c1.volume * c1.centroid;
    EXPECT_LT(s1.norm(), 1e-12 * V * L);
    // second moments: children about their centroids + parallel axis = parent
    const Mat3 I = parent_frame_inertia(c0) + parallel_axis(c0.volume, c0.centroid) +
        parent_frame_inertia(c1) + parallel_axis(c1.volume, c1.centroid);
    EXPECT_LT((I - mp.inertia).norm(), 1e-12 * mp.inertia.norm()) << trial;
    // Gruenbaum: a plane through the centroid leaves at least (3/4)^3 of the volume on each side
    EXPECT_GT(std::min(c0.volume, c1.volume), 0.42 * V);
    for (int k = 0; k < 2; k++) {
      const SplitChild &c = g.child[k];
      // own frame: centred, principal, right-handed
      const MassProperties cm = c.poly.mass_properties();
      EXPECT_NEAR(cm.volume, c.volume, 1e-12 * V);
      EXPECT_LT(cm.centroid.norm(), 1e-12 * L);
      for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++)
          EXPECT_NEAR(cm.inertia(r, q), r == q ? c.moments[r] : 0.0, 1e-12 * mp.inertia.norm());
      EXPECT_NEAR(c.axes.determinant(), 1.0, 1e-12);
      EXPECT_LT(c.poly.area_vector_sum().norm(), 1e-12 * L * L);
      EXPECT_GT(c.inscribed, 0.0);
      EXPECT_GE(c.circumscribed, c.inscribed);
    }
    // the two caps are one facet seen from both sides
    const FacetProperties &k0 = c0.face_parent[c0.cap], &k1 = c1.face_parent[c1.cap];
    EXPECT_NEAR(k0.area, k1.area, 1e-12 * k0.area);
    EXPECT_LT((k0.centroid - k1.centroid).norm(), 1e-12 * L);
    EXPECT_LT((k0.normal - a).norm(), 1e-12);
    EXPECT_LT((k1.normal + a).norm(), 1e-12);
  }
}

TEST(SplitGeometry, CutFacetPartsCombineToTheFacet)
{
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int ncut = 0;
  for (int trial = 0; trial < 20; trial++) {
    const ConvexPolyhedron p = random_cell(gen);
    const Vec3 a = Vec3(u(gen), u(gen), u(gen)).normalized();
    const SplitGeometry g = split_polyhedron(p, a, 1e-12);
    ASSERT_TRUE(g.ok);
    for (int f = 0; f < (int) p.faces.size(); f++) {
      int part[2] = {-1, -1};
      for (int k = 0; k < 2; k++)
        for (int q = 0; q < (int) g.child[k].origin.size(); q++)
          if (g.child[k].origin[q] == f) part[k] = q;
      const FacetProperties whole = p.facet(f);
      // a face a child inherits keeps its tag and lies in the parent face's plane
      for (int k = 0; k < 2; k++)
        if (part[k] >= 0) {
          EXPECT_EQ(g.child[k].poly.faces[part[k]].tag, p.faces[f].tag);
          const FacetProperties &fp = g.child[k].face_parent[part[k]];
          EXPECT_LT((fp.normal - whole.normal).norm(), 1e-10);
          EXPECT_NEAR(whole.normal.dot(fp.centroid - whole.centroid), 0.0, 1e-12);
        }
      if (part[0] < 0 || part[1] < 0) continue;
      ncut++;
      const FacetProperties &p0 = g.child[0].face_parent[part[0]];
      const FacetProperties &p1 = g.child[1].face_parent[part[1]];
      EXPECT_NEAR(p0.area + p1.area, whole.area, 1e-12 * whole.area);
      const Vec3 c = (p0.area * p0.centroid + p1.area * p1.centroid) / (p0.area + p1.area);
      EXPECT_LT((c - whole.centroid).norm(), 1e-12);
      // second moments about the whole facet's centroid (parallel axis)
      Mat3 S = facet_second_moment(p0) + facet_second_moment(p1);
      for (const FacetProperties *q : {&p0, &p1}) {
        const Vec3 d = q->centroid - whole.centroid;
        S += q->area * d * d.transpose();
      }
      EXPECT_LT((S - facet_second_moment(whole)).norm(), 1e-12 * facet_second_moment(whole).norm());
    }
  }
  EXPECT_GT(ncut, 40);    // the test saw cut facets
}

/* ---------------------------------------------------------------------- */

namespace {

Mat3 rot(const Vec3 &rv)
{
  if (rv.norm() == 0.0) return Mat3::Identity();
  return Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
}

void to_quat(const Mat3 &R, double *q)
{
  Eigen::Quaterniond e(R);
  e.normalize();
  q[0] = e.w();
  q[1] = e.x();
  q[2] = e.y();
  q[3] = e.z();
}

struct GrainState {
  Vec3 x;
  double q[4], R[9];
  void set(const Vec3 &x_, const double *q_)
  {
    x = x_;
    for (int k = 0; k < 4; k++) q[k] = q_[k];
    rbsn::quat_to_mat(q, R);
  }
};

// a bond between two rotated grains across a skew rectangular facet
struct Bond {
  double rec[REC_SIZE];
  GrainState A0, B0;    // reference
  Vec3 c, n, s, t;      // facet centroid, normal (A -> B), in-plane frame (lab, reference)
  double a = 0.005, b = 0.003, h = 0.011, E = 60e9;

  Bond()
  {
    n = Vec3(0.3, -0.5, 0.81).normalized();
    s = n.cross(Vec3(0.2, 0.9, -0.1)).normalized();
    t = n.cross(s);
    const Vec3 xA(0.001, -0.002, 0.003);
    // centroid off the nucleus segment, as on a Voronoi facet
    c = xA + 0.5 * h * n + 0.0007 * s - 0.0004 * t;
    const Vec3 xB = xA + h * n + 0.0002 * s;
    double qa[4], qb[4];
    to_quat(rot(Vec3(0.4, -0.7, 1.1)), qa);
    to_quat(rot(Vec3(-1.3, 0.2, 0.5)), qb);
    A0.set(xA, qa);
    B0.set(xB, qb);
    // rectangle a (along s) x b (along t): Jss = int s^2 dA, Jtt = int t^2 dA
    const double Jss = a * a * a * b / 12.0, Jtt = a * b * b * b / 12.0;
    rbsn_make_record(a * b, c.data(), n.data(), s.data(), Jss, Jtt, 0.0, h, A0.x.data(),
                     B0.x.data(), A0.R, B0.R, A0.q, B0.q, rec);
  }
};

struct Eval {
  Vec3 F, TA, TB;
};

Eval eval(const double *rec, const GrainState &A, const GrainState &B, double E)
{
  double f[3], ta[3], tb[3];
  rbsn_bond(rec, E, 1.0, A.x.data(), B.x.data(), A.R, B.R, A.q, B.q, f, ta, tb);
  return {Vec3(f), Vec3(ta), Vec3(tb)};
}

// the current state (displacements of about 1e-3 of the bond length, so that the forces
// are not dominated by the round-off of the positions): B displaced by u and turned by th relative to A, all turned by Rall
void deform(const Bond &bd, const Vec3 &u, const Vec3 &th, GrainState &A, GrainState &B)
{
  const Mat3 Rall = rot(Vec3(0.3, 0.1, -0.2));
  const Mat3 RA0 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(bd.A0.R);
  const Mat3 RB0 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(bd.B0.R);
  double qa[4], qb[4];
  to_quat(Rall * RA0, qa);
  to_quat(Rall * rot(th) * RB0, qb);
  A.set(Rall * bd.A0.x, qa);
  B.set(Rall * (bd.B0.x + u), qb);
}

Mat3 mat(const double *R)
{
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
}

// a new body frame for a grain: centre moved by c (body frame), axes turned by V
void new_frame(const GrainState &G, const Vec3 &c, const Mat3 &V, GrainState &out, double *Q,
               double *o, double *rq)
{
  const Mat3 R = mat(G.R);
  double qv[4], qn[4];
  to_quat(V, qv);
  rbsn::quat_mul(G.q, qv, qn);
  out.set(G.x + R * c, qn);
  const Mat3 Qm = V.transpose();
  const Vec3 om = -(Qm * c);
  for (int r = 0; r < 3; r++) {
    for (int q = 0; q < 3; q++) Q[3 * r + q] = Qm(r, q);
    o[r] = om[r];
  }
  for (int k = 0; k < 4; k++) rq[k] = qv[k];
}

}    // namespace

TEST(BondRecord, NewBodyFrameChangesNoForce)
{
  Bond bd;
  GrainState A, B;
  deform(bd, Vec3(2e-5, -1e-5, 3e-5), Vec3(2e-5, -3e-5, 1e-5), A, B);
  const Eval e0 = eval(bd.rec, A, B, bd.E);
  const double fs = e0.F.norm(), ts = std::max(e0.TA.norm(), e0.TB.norm());
  ASSERT_GT(fs, 0.0);
  const Mat3 V = rot(Vec3(0.9, -0.4, 0.3));
  const Vec3 c(0.0012, -0.0008, 0.0005);
  for (int end = 0; end < 2; end++) {
    double rec[REC_SIZE], Q[9], o[3], rq[4];
    for (int k = 0; k < REC_SIZE; k++) rec[k] = bd.rec[k];
    GrainState A2 = A, B2 = B;
    new_frame(end == 0 ? A : B, c, V, end == 0 ? A2 : B2, Q, o, rq);
    record::change_frame(rec, end, Q, o, rq);
    const Eval e1 = eval(rec, A2, B2, bd.E);
    EXPECT_LT((e1.F - e0.F).norm(), 1e-12 * fs) << "end " << end;
    // the torque about the grain's new centre
    const Vec3 shift = (end == 0 ? A2.x - A.x : B2.x - B.x);
    const Vec3 TA = end == 0 ? Vec3(e0.TA - shift.cross(e0.F)) : e0.TA;
    const Vec3 TB = end == 1 ? Vec3(e0.TB + shift.cross(e0.F)) : e0.TB;
    EXPECT_LT((e1.TA - TA).norm(), 1e-12 * ts) << "end " << end;
    EXPECT_LT((e1.TB - TB).norm(), 1e-12 * ts) << "end " << end;
  }
}

TEST(BondRecord, SwappedEndsChangeNoForce)
{
  Bond bd;
  GrainState A, B;
  // no relative rotation: exact
  deform(bd, Vec3(2e-5, -1e-5, 3e-5), Vec3::Zero(), A, B);
  Eval e0 = eval(bd.rec, A, B, bd.E);
  double rec[REC_SIZE];
  for (int k = 0; k < REC_SIZE; k++) rec[k] = bd.rec[k];
  record::swap_ends(rec);
  Eval e1 = eval(rec, B, A, bd.E);
  EXPECT_LT((e1.F + e0.F).norm(), 1e-12 * e0.F.norm());
  EXPECT_LT((e1.TA - e0.TB).norm(), 1e-12 * e0.TB.norm());
  EXPECT_LT((e1.TB - e0.TA).norm(), 1e-12 * e0.TA.norm());
  // swapping twice gives the record back
  record::swap_ends(rec);
  for (int k = 0; k < REC_SIZE; k++) EXPECT_NEAR(rec[k], bd.rec[k], 1e-15 * (1.0 + std::fabs(bd.rec[k])));

  // with a relative rotation th: the force stays exact (alpha = 1), the moments change
  // at second order, i.e. by O(th) of themselves
  const double th = 3e-5;
  deform(bd, Vec3(2e-5, -1e-5, 3e-5), Vec3(th, -th, 0.5 * th), A, B);
  e0 = eval(bd.rec, A, B, bd.E);
  for (int k = 0; k < REC_SIZE; k++) rec[k] = bd.rec[k];
  record::swap_ends(rec);
  e1 = eval(rec, B, A, bd.E);
  EXPECT_LT((e1.F + e0.F).norm(), 1e-12 * e0.F.norm());
  EXPECT_LT((e1.TA - e0.TB).norm(), 10 * th * e0.TB.norm());
  EXPECT_LT((e1.TB - e0.TA).norm(), 10 * th * e0.TA.norm());
  // a wrong sign in the swap would miss by the whole moment
  EXPECT_GT((e1.TA - e0.TB).norm(), 0.0);
}

TEST(BondRecord, SplitFacetPartsCarryTheWholeForce)
{
  Bond bd;
  // cut the rectangle by the line s = e (lab frame at the reference): two rectangles
  const double e = 0.0011;
  const double a = bd.a, b = bd.b;
  const double a0 = 0.5 * a + e, a1 = 0.5 * a - e;    // widths along s
  const double w[2] = {a0 / a, a1 / a};
  const double off[2] = {-0.5 * a + 0.5 * a0 - 0.0, 0.5 * a - 0.5 * a1};
  for (int end = 0; end < 2; end++) {
    // the parts in the body frame of the grain at `end` (reference state)
    const Mat3 R = mat(end == 0 ? bd.A0.R : bd.B0.R);
    double parts[2][REC_SIZE];
    for (int k = 0; k < 2; k++) {
      const double ak = k == 0 ? a0 : a1;
      const Vec3 dc = R.transpose() * (off[k] * bd.s);
      const Vec3 sb = R.transpose() * bd.s, tb = R.transpose() * bd.t;
      const Mat3 S = ak * ak * ak * b / 12.0 * sb * sb.transpose() + ak * b * b * b / 12.0 * tb * tb.transpose();
      record::split_part(bd.rec, end, w[k], dc.data(), S.data(), parts[k]);
      EXPECT_NEAR(parts[k][REC_AREA], ak * b, 1e-15);
      EXPECT_NEAR(parts[k][REC_KW], w[k], 1e-15);
    }
    for (const double th : {0.0, 1e-6}) {
      GrainState A, B;
      deform(bd, Vec3(2e-5, -1e-5, 3e-5), Vec3(th, -2 * th, th), A, B);
      const Eval e0 = eval(bd.rec, A, B, bd.E);
      const Eval p0 = eval(parts[0], A, B, bd.E), p1 = eval(parts[1], A, B, bd.E);
      EXPECT_LT((p0.F + p1.F - e0.F).norm(), 1e-12 * e0.F.norm()) << "end " << end << " th " << th;
      const double tol = th == 0.0 ? 1e-12 : 1e-4;
      EXPECT_LT((p0.TA + p1.TA - e0.TA).norm(), tol * e0.TA.norm()) << "end " << end << " th " << th;
      EXPECT_LT((p0.TB + p1.TB - e0.TB).norm(), tol * e0.TB.norm()) << "end " << end << " th " << th;
    }
  }
}

TEST(BondRecord, EstimatorWeightsFollowTheEnds)
{
  // the weight vectors of fix fictitious-stress (symmetric form) are body-frame vectors of
  // their end: a new frame turns them with it, swapped ends swap them, a split facet and a
  // split child's end drop them
  Bond bd;
  GrainState A, B;
  deform(bd, Vec3(2e-5, -1e-5, 3e-5), Vec3(2e-5, -3e-5, 1e-5), A, B);
  double rec[REC_SIZE], Q[9], o[3], rq[4];
  for (int k = 0; k < REC_SIZE; k++) rec[k] = bd.rec[k];
  const double ga[3] = {1.0, -2.0, 0.5}, gb[3] = {-0.3, 0.7, 2.0};
  for (int k = 0; k < 3; k++) {
    rec[REC_GA + k] = ga[k];
    rec[REC_GB + k] = gb[k];
  }
  rec[REC_GOKA] = 1.0;
  rec[REC_GOKB] = 0.0;
  GrainState A2 = A;
  new_frame(A, Vec3(0.0012, -0.0008, 0.0005), rot(Vec3(0.9, -0.4, 0.3)), A2, Q, o, rq);
  record::change_frame(rec, record::END_A, Q, o, rq);
  for (int k = 0; k < 3; k++) {
    EXPECT_NEAR(rec[REC_GA + k], Q[3 * k] * ga[0] + Q[3 * k + 1] * ga[1] + Q[3 * k + 2] * ga[2],
                1e-15);
    EXPECT_EQ(rec[REC_GB + k], gb[k]);
  }
  double turned[3] = {rec[REC_GA], rec[REC_GA + 1], rec[REC_GA + 2]};
  record::swap_ends(rec);
  for (int k = 0; k < 3; k++) {
    EXPECT_EQ(rec[REC_GA + k], gb[k]);
    EXPECT_EQ(rec[REC_GB + k], turned[k]);
  }
  EXPECT_EQ(rec[REC_GOKA], 0.0);
  EXPECT_EQ(rec[REC_GOKB], 1.0);
  record::drop_weights(rec, record::END_B);
  EXPECT_EQ(rec[REC_GOKB], 0.0);
  rec[REC_GOKA] = rec[REC_GOKB] = 1.0;
  const double dc[3] = {0.0, 0.0, 0.0}, S[9] = {1e-8, 0, 0, 0, 1e-8, 0, 0, 0, 0};
  double part[REC_SIZE];
  record::split_part(rec, record::END_A, 0.5, dc, S, part);
  EXPECT_EQ(part[REC_GOKA], 0.0);
  EXPECT_EQ(part[REC_GOKB], 0.0);
}
