// RBSN facet-bond kernel (src/LDEM/ldem_rbsn.h): one bond, each of the six spring modes
// prescribed alone, against the analytic forces and moments; rigid motions give nothing.
#include "ldem_lsq.h"
#include "ldem_rbsn.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace LDEM;

namespace {

struct Pair {
  // grain A at the origin, grain B at (h, 0, 0); facet: rectangle at x = h/2,
  // extent a along y, b along z; E_R, alpha
  double h = 0.012, a = 0.006, b = 0.004, E = 60e9, alpha = 1.0;
  double rec[REC_SIZE];
  double Jyy() const { return a * a * a * b / 12.0; }    // int y^2 dA
  double Jzz() const { return a * b * b * b / 12.0; }    // int z^2 dA
  double area() const { return a * b; }

  // facet frame s at angle phi from y in the facet plane (phi != 0 gives Jst != 0)
  explicit Pair(double phi = 0.0, double alpha_ = 1.0) : alpha(alpha_)
  {
    const double c = std::cos(phi), sn = std::sin(phi);
    const double s[3] = {0.0, c, sn};
    const double Jss = c * c * Jyy() + sn * sn * Jzz();
    const double Jtt = sn * sn * Jyy() + c * c * Jzz();
    const double Jst = c * sn * (Jzz() - Jyy());
    const double cen[3] = {h / 2, 0, 0}, n[3] = {1, 0, 0};
    const double xA[3] = {0, 0, 0}, xB[3] = {h, 0, 0};
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, q[4] = {1, 0, 0, 0};
    rbsn_make_record(area(), cen, n, s, Jss, Jtt, Jst, h, xA, xB, I, I, q, q, rec);
  }

  // B moved: rotated by rotvec th about the point p, then translated by u
  void eval(const Eigen::Vector3d &u, const Eigen::Vector3d &th, const Eigen::Vector3d &p,
            Eigen::Vector3d &F, Eigen::Vector3d &TA, Eigen::Vector3d &TB,
            const Eigen::Matrix3d &Rall = Eigen::Matrix3d::Identity()) const
  {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    if (th.norm() > 0) R = Eigen::AngleAxisd(th.norm(), th.normalized()).toRotationMatrix();
    const Eigen::Vector3d xB0(h, 0, 0);
    Eigen::Vector3d xB = p + R * (xB0 - p) + u;
    // apply an overall rigid rotation of the pair
    Eigen::Vector3d xA = Eigen::Vector3d::Zero();
    xA = Rall * xA;
    xB = Rall * xB;
    const Eigen::Matrix3d RA = Rall, RB = Rall * R;
    Eigen::Quaterniond qa(RA), qb(RB);
    double qA[4] = {qa.w(), qa.x(), qa.y(), qa.z()}, qB[4] = {qb.w(), qb.x(), qb.y(), qb.z()};
    double rA[9], rB[9];
    rbsn::quat_to_mat(qA, rA);
    rbsn::quat_to_mat(qB, rB);
    double f[3], ta[3], tb[3];
    rbsn_bond(rec, E, alpha, xA.data(), xB.data(), rA, rB, qA, qB, f, ta, tb);
    F = Eigen::Vector3d(f);
    TA = Eigen::Vector3d(ta);
    TB = Eigen::Vector3d(tb);
  }
};

const Eigen::Vector3d ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1), zero(0, 0, 0);

void expect_vec(const Eigen::Vector3d &got, const Eigen::Vector3d &want, double scale,
                double tol, const char *what)
{
  for (int k = 0; k < 3; k++)
    EXPECT_NEAR(got[k], want[k], tol * scale) << what << " component " << k;
}

}    // namespace

TEST(RBSNKernel, NormalSpring)
{
  Pair P;
  const double d = 1e-7;
  Eigen::Vector3d F, TA, TB;
  P.eval(d * ex, zero, zero, F, TA, TB);
  const double kn = P.E * P.area() / P.h;
  expect_vec(F, kn * d * ex, kn * d, 1e-9, "F");    // tension pulls A towards B (1e-9: d/h = 1e-5 cancellation)
  expect_vec(TA, zero, kn * d * P.h, 1e-12, "TA");
  expect_vec(TB, zero, kn * d * P.h, 1e-12, "TB");
}

TEST(RBSNKernel, ShearSprings)
{
  for (double alpha : {1.0, 0.4}) {
    Pair P(0.0, alpha);
    const double d = 1e-7, ks = alpha * P.E * P.area() / P.h;
    for (const Eigen::Vector3d &dir : {ey, ez}) {
      Eigen::Vector3d F, TA, TB;
      P.eval(d * dir, zero, zero, F, TA, TB);
      expect_vec(F, ks * d * dir, ks * d, 1e-9, "F");
      // force at the facet (midpoint of the two facet points): lever h/2 on each grain
      const Eigen::Vector3d lA = Eigen::Vector3d(P.h / 2, 0, 0) + 0.5 * d * dir;
      expect_vec(TA, lA.cross(F), ks * d * P.h, 1e-12, "TA");
      // angular momentum balance of the pair: TA + TB + xB x (-F) = 0
      const Eigen::Vector3d xB = Eigen::Vector3d(P.h, 0, 0) + d * dir;
      expect_vec(TA + TB + xB.cross(-F), zero, ks * d * P.h, 1e-12, "balance");
    }
  }
}

TEST(RBSNKernel, TorsionSpring)
{
  for (double alpha : {1.0, 0.3}) {
    Pair P(0.0, alpha);
    const double th = 1e-6;
    const Eigen::Vector3d c(P.h / 2, 0, 0);
    Eigen::Vector3d F, TA, TB;
    P.eval(zero, th * ex, c, F, TA, TB);
    const double kt = alpha * P.E * (P.Jyy() + P.Jzz()) / P.h;
    expect_vec(F, zero, kt * th / P.h, 1e-9, "F");
    expect_vec(TA, kt * th * ex, kt * th, 1e-9, "TA");
    expect_vec(TB, -kt * th * ex, kt * th, 1e-9, "TB");
  }
}

TEST(RBSNKernel, BendingSprings)
{
  // rotation about an in-plane axis through the facet centroid: no displacement there
  const double th = 1e-6;
  const Eigen::Vector3d c(0.006, 0, 0);
  for (double phi : {0.0, 0.5236, 1.1}) {    // skew facet frames test the sign of Jst
    Pair P(phi);
    Eigen::Vector3d F, TA, TB;
    // about y: resisted by int z^2 dA; about z: by int y^2 dA
    P.eval(zero, th * ey, c, F, TA, TB);
    const double My = P.E * P.Jzz() / P.h * th;
    expect_vec(TA, My * ey, My, 1e-9, "TA(y)");
    expect_vec(TB, -My * ey, My, 1e-9, "TB(y)");
    expect_vec(F, zero, My / P.h, 1e-8, "F(y)");
    P.eval(zero, th * ez, c, F, TA, TB);
    const double Mz = P.E * P.Jyy() / P.h * th;
    expect_vec(TA, Mz * ez, Mz, 1e-9, "TA(z)");
    expect_vec(F, zero, Mz / P.h, 1e-8, "F(z)");
    // a skew axis: moment = (E/h) J . theta with the full second-moment tensor
    const Eigen::Vector3d ax = (ey + 2.0 * ez).normalized();
    P.eval(zero, th * ax, c, F, TA, TB);
    const Eigen::Vector3d M = P.E / P.h * th * Eigen::Vector3d(0, P.Jzz() * ax[1], P.Jyy() * ax[2]);
    expect_vec(TA, M, M.norm(), 1e-9, "TA(skew)");
  }
}

TEST(RBSNKernel, RigidMotionsGiveNoForce)
{
  Pair P(0.3);
  std::mt19937 gen(42);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double kn = P.E * P.area() / P.h, fref = kn * 1e-4 * P.h;    // force of a 1e-4 strain
  for (int trial = 0; trial < 50; trial++) {
    Eigen::Vector3d axis(U(gen), U(gen), U(gen));
    const double angle = M_PI * U(gen) * 2.0;    // up to a full turn
    const Eigen::Matrix3d Rall = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
    Eigen::Vector3d F, TA, TB;
    P.eval(zero, zero, zero, F, TA, TB, Rall);
    EXPECT_LT(F.norm(), 1e-9 * fref);
    EXPECT_LT(TA.norm(), 1e-9 * fref * P.h);
    EXPECT_LT(TB.norm(), 1e-9 * fref * P.h);
  }
}

TEST(RBSNKernel, ModesAreFrameInvariant)
{
  // the same relative motion seen after a large rigid rotation gives the rotated forces
  Pair P(0.4, 0.7);
  const Eigen::Vector3d u(2e-7, -1e-7, 3e-7), th(1e-6, -2e-6, 0.5e-6);
  Eigen::Vector3d F0, TA0, TB0, F1, TA1, TB1;
  P.eval(u, th, Eigen::Vector3d(0.006, 0, 0), F0, TA0, TB0);
  const Eigen::Matrix3d Rall =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  P.eval(u, th, Eigen::Vector3d(0.006, 0, 0), F1, TA1, TB1, Rall);
  expect_vec(F1, Rall * F0, F0.norm(), 1e-9, "F");
  expect_vec(TA1, Rall * TA0, TA0.norm(), 1e-9, "TA");
  expect_vec(TB1, Rall * TB0, TB0.norm(), 1e-9, "TB");
}

TEST(RBSNKernel, EnergyIsHalfWork)
{
  Pair P(0.2, 0.8);
  const Eigen::Vector3d u(2e-7, -1e-7, 3e-7);
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, q[4] = {1, 0, 0, 0};
  const double xA[3] = {0, 0, 0}, xB[3] = {P.h + u[0], u[1], u[2]};
  double f[3], ta[3], tb[3];
  const double e = rbsn_bond(P.rec, P.E, P.alpha, xA, xB, I, I, q, q, f, ta, tb);
  // F = K u on A; energy = u.K.u / 2 = u.F / 2
  EXPECT_NEAR(e, 0.5 * (u[0] * f[0] + u[1] * f[1] + u[2] * f[2]), 1e-12 * std::fabs(e));
}

// The rotation vector of a unit quaternion: the small-angle series branch agrees with the
// closed form 2 atan2(|v|, w) / |v| v to round-off on both sides of its threshold
// (t = |v| / w = 0.03), and both give the angle of the rotation for any axis and angle.
TEST(RBSNKernel, RotationVectorSeriesMatchesClosedForm)
{
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  int n_series = 0, n_closed = 0;
  for (double ang : {1e-12, 1e-8, 1e-5, 1e-3, 0.02, 0.059, 0.05998, 0.06, 0.06002, 0.061, 0.3,
                     1.0, 2.5, 3.1}) {
    for (int k = 0; k < 20; k++) {
      Eigen::Vector3d axis(g(rng), g(rng), g(rng));
      axis.normalize();
      const double sgn = (k % 2) ? -1.0 : 1.0;    // q and -q are the same rotation
      const double q[4] = {sgn * std::cos(0.5 * ang), sgn * std::sin(0.5 * ang) * axis[0],
                           sgn * std::sin(0.5 * ang) * axis[1], sgn * std::sin(0.5 * ang) * axis[2]};
      double th[3];
      rbsn::quat_to_rotvec(q, th);
      const Eigen::Vector3d got(th[0], th[1], th[2]);
      // closed form, sign-normalized
      const double w = std::fabs(q[0]);
      const Eigen::Vector3d v = Eigen::Vector3d(q[1], q[2], q[3]) * (q[0] < 0.0 ? -1.0 : 1.0);
      const Eigen::Vector3d ref = 2.0 * std::atan2(v.norm(), w) / v.norm() * v;
      EXPECT_LE((got - ref).norm(), 4e-16 * ref.norm()) << "angle " << ang;
      EXPECT_NEAR(got.norm(), ang, 1e-15 * std::max(1.0, ang)) << "angle " << ang;
      (v.norm() / w < 0.03 ? n_series : n_closed)++;
    }
  }
  // both branches were exercised
  EXPECT_GT(n_series, 100);
  EXPECT_GT(n_closed, 100);
}


// A random pose of the pair: A rotated by up to 3 rad about a random axis, B by as much
// plus a relative rotation of up to `tilt` rad, B's centre moved by up to `shift` from
// its reference place; rotation matrices from the quaternions, as the bond loop has them.
struct Pose {
  Eigen::Matrix3d Rall, Rb;
  Eigen::Vector3d xA, xB;
  double qA[4], qB[4], rA[9], rB[9];
};
template <class Gen> Pose random_pose(const Pair &P, Gen &gen, double tilt, double shift)
{
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Pose s;
  s.Rall = Eigen::AngleAxisd(3.0 * U(gen), Eigen::Vector3d(U(gen), U(gen), U(gen)).normalized())
               .toRotationMatrix();
  s.Rb = s.Rall *
      Eigen::AngleAxisd(tilt * U(gen), Eigen::Vector3d(U(gen), U(gen), U(gen)).normalized())
          .toRotationMatrix();
  s.xA = Eigen::Vector3d(U(gen), U(gen), U(gen));
  s.xB = s.xA + s.Rall * Eigen::Vector3d(P.h, 0, 0) +
      shift * Eigen::Vector3d(U(gen), U(gen), U(gen));
  const Eigen::Quaterniond qa(s.Rall), qb(s.Rb);
  const double qA[4] = {qa.w(), qa.x(), qa.y(), qa.z()}, qB[4] = {qb.w(), qb.x(), qb.y(), qb.z()};
  for (int k = 0; k < 4; k++) {
    s.qA[k] = qA[k];
    s.qB[k] = qB[k];
  }
  rbsn::quat_to_mat(s.qA, s.rA);
  rbsn::quat_to_mat(s.qB, s.rB);
  return s;
}

// The facet output of rbsn_bond (what fix fictitious-stress's force average reads from the
// bond loop) is exactly what the fix computes on its own (LDEM::lsq::facet_point_normal):
// the force point is the midpoint of the two facet points, the normal A's facet normal.
// Bit for bit, so that the fused bond loop does not change a result; and the forces and
// torques do not depend on whether the output is asked for.
TEST(RBSNKernel, FacetOutputIsTheFixsFacetPointAndNormal)
{
  Pair P(0.3, 0.8);
  std::mt19937 gen(7);
  for (int trial = 0; trial < 20; trial++) {
    const Pose ps = random_pose(P, gen, 1e-3, 1e-5);
    const Eigen::Matrix3d &Rall = ps.Rall, &Rb = ps.Rb;
    const Eigen::Vector3d &xA = ps.xA, &xB = ps.xB;
    const double *qA = ps.qA, *qB = ps.qB, *rA = ps.rA, *rB = ps.rB;
    double f0[3], ta0[3], tb0[3], f1[3], ta1[3], tb1[3], facet[6], pm[3], nl[3];
    rbsn_bond(P.rec, P.E, P.alpha, xA.data(), xB.data(), rA, rB, qA, qB, f0, ta0, tb0);
    rbsn_bond(P.rec, P.E, P.alpha, xA.data(), xB.data(), rA, rB, qA, qB, f1, ta1, tb1, nullptr,
              facet);
    lsq::facet_point_normal(P.rec, xA.data(), xB.data(), rA, rB, pm, nl);
    for (int k = 0; k < 3; k++) {
      EXPECT_EQ(facet[k], pm[k]);
      EXPECT_EQ(facet[3 + k], nl[k]);
      EXPECT_EQ(f0[k], f1[k]);
      EXPECT_EQ(ta0[k], ta1[k]);
      EXPECT_EQ(tb0[k], tb1[k]);
    }
    // and the point is the midpoint of the two grains' images of the facet centroid
    const Eigen::Vector3d cA = xA + Rall * Eigen::Vector3d(P.h / 2, 0, 0);
    const Eigen::Vector3d cB = xB + Rb * Eigen::Vector3d(-P.h / 2, 0, 0);
    const Eigen::Vector3d mid = 0.5 * (cA + cB);
    for (int k = 0; k < 3; k++) EXPECT_NEAR(facet[k], mid[k], 1e-14);
    const Eigen::Vector3d n = Rall * ex;
    for (int k = 0; k < 3; k++) EXPECT_NEAR(facet[3 + k], n[k], 1e-14);
  }
}

// The one-pass kernel of force average (rbsn_bond_traction): the spring force is
// rbsn_bond's, bit for bit; the fictitious force on A is (A/2) S n with A's facet normal;
// the torques are those of the total force at the facet point (the midpoint of the two
// facet points) plus the spring moments, so that the pair conserves linear and angular
// momentum: TA + TB + (xA - xB) x (F + Ff) = 0 (a lever from the wrong point or a force left
// out of the torques fails that at 1e-3 of the scale); with no stress it is rbsn_bond.
TEST(RBSNKernel, OnePassSpringsAndFacetForce)
{
  Pair P(0.3, 1.0);
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; trial++) {
    const Pose ps = random_pose(P, gen, 1e-3, 1e-5);
    const double *xA = ps.xA.data(), *xB = ps.xB.data();
    double f0[3], ta0[3], tb0[3], facet[6];
    rbsn_bond(P.rec, P.E, P.alpha, xA, xB, ps.rA, ps.rB, ps.qA, ps.qB, f0, ta0, tb0, nullptr,
              facet);
    double S[6];
    for (double &v : S) v = 1e9 * U(gen);    // facet forces above the springs
    double F[3], Ff[3], TA[3], TB[3];
    rbsn_bond_traction(P.rec, P.E, P.alpha, xA, xB, ps.rA, ps.rB, ps.qA, ps.qB, S, F, Ff, TA,
                       TB);
    const double *nl = facet + 3, ha = 0.5 * P.area();
    const double want[3] = {ha * (S[0] * nl[0] + S[3] * nl[1] + S[4] * nl[2]),
                            ha * (S[3] * nl[0] + S[1] * nl[1] + S[5] * nl[2]),
                            ha * (S[4] * nl[0] + S[5] * nl[1] + S[2] * nl[2])};
    Eigen::Vector3d Ft, la, lb, pm(facet[0], facet[1], facet[2]);
    for (int k = 0; k < 3; k++) {
      EXPECT_EQ(F[k], f0[k]);
      EXPECT_NEAR(Ff[k], want[k], 1e-12 * ha * 1e9);
      Ft[k] = F[k] + Ff[k];
    }
    EXPECT_GT(Eigen::Vector3d(Ff[0], Ff[1], Ff[2]).norm(), Eigen::Vector3d(f0).norm());
    la = pm - ps.xA;
    lb = pm - ps.xB;
    const Eigen::Vector3d dA = la.cross(Ft) - la.cross(Eigen::Vector3d(f0)),
                          dB = -lb.cross(Ft) + lb.cross(Eigen::Vector3d(f0));
    const double scale = Ft.norm() * P.h;
    const Eigen::Vector3d L = Eigen::Vector3d(TA) + Eigen::Vector3d(TB) + (ps.xA - ps.xB).cross(Ft);
    EXPECT_LT(L.norm(), 1e-12 * scale);
    for (int k = 0; k < 3; k++) {
      EXPECT_NEAR(TA[k], ta0[k] + dA[k], 1e-12 * scale);
      EXPECT_NEAR(TB[k], tb0[k] + dB[k], 1e-12 * scale);
    }
    // no stress (a bond outside the fix's group): rbsn_bond exactly, Ff zero
    rbsn_bond_traction(P.rec, P.E, P.alpha, xA, xB, ps.rA, ps.rB, ps.qA, ps.qB, nullptr, F, Ff,
                       TA, TB);
    for (int k = 0; k < 3; k++) {
      EXPECT_EQ(F[k], f0[k]);
      EXPECT_EQ(Ff[k], 0.0);
      EXPECT_EQ(TA[k], ta0[k]);
      EXPECT_EQ(TB[k], tb0[k]);
    }
  }
}

// The least-squares sums of fix fictitious-stress are made in the lab frame (T = R S, with
// A's facet normal from the spring kernel or made by the sum itself) and turned into the
// body-frame sums S = R^T T and the lab gradient R S M^-1 R^T per grain: both equal the
// body-frame definition S = sum w (R^T D - h m) (x) h m of each end, for bonds under a
// finite rotation, a stretch and a relative rotation (a wrong sign, frame or end would
// fail at 1e-2 or worse).
TEST(RBSNKernel, LabFrameSumsAreTheBodyFrameLeastSquaresSums)
{
  Pair P(0.3, 0.8);
  // nuclei off the centres (as after a split) so that the nucleus offsets matter
  for (int k = 0; k < 3; k++) {
    P.rec[REC_PA + k] += 1e-3 * (k + 1);
    P.rec[REC_PB + k] -= 7e-4 * (k + 2);
  }
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 20; trial++) {
    const Pose ps = random_pose(P, gen, 1e-2, 1e-4);
    const Eigen::Vector3d &xA = ps.xA, &xB = ps.xB;
    const double *qA = ps.qA, *qB = ps.qB, *rA = ps.rA, *rB = ps.rB;

    // the definition, per end in its body frame
    double uA[3], uB[3], SA[9] = {0}, SB[9] = {0};
    lsq::nucleus_jumps(P.rec, xA.data(), xB.data(), rA, rB, uA, uB);
    const double w = P.rec[REC_KA], h = P.rec[REC_H];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        SA[3 * p + q] = w * uA[p] * h * P.rec[REC_N + q];
        SB[3 * p + q] = w * uB[p] * (-h * P.rec[REC_NB + q]);
      }
    double scale = 0.0;
    for (int k = 0; k < 9; k++) scale = std::max({scale, std::abs(SA[k]), std::abs(SB[k])});
    ASSERT_GT(scale, 0.0);

    // the lab-frame sums, with A's normal from the kernel and without it
    double facet[6], F[3], TA[3], TB[3];
    rbsn_bond(P.rec, P.E, P.alpha, xA.data(), xB.data(), rA, rB, qA, qB, F, TA, TB, nullptr,
              facet);
    double TA1[9] = {0}, TB1[9] = {0}, TA2[9] = {0}, TB2[9] = {0};
    lsq::tally_bond(P.rec, xA.data(), xB.data(), rA, rB, facet + 3, TA1, TB1);
    lsq::tally_bond(P.rec, xA.data(), xB.data(), rA, rB, nullptr, TA2, TB2);
    double SA1[9], SB1[9];
    lsq::body_sums(TA1, rA, SA1);
    lsq::body_sums(TB1, rB, SB1);
    for (int k = 0; k < 9; k++) {
      EXPECT_EQ(TA1[k], TA2[k]);
      EXPECT_EQ(TB1[k], TB2[k]);
      EXPECT_NEAR(SA1[k], SA[k], 1e-12 * scale);
      EXPECT_NEAR(SB1[k], SB[k], 1e-12 * scale);
    }

    // the lab gradient R (S M^-1) R^T, for any M^-1
    double Mi[9];
    for (int k = 0; k < 9; k++) Mi[k] = U(gen);
    double Gl[9];
    lsq::lab_gradient(TA1, Mi, rA, Gl);
    Eigen::Matrix3d S, Mm, R;
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        S(p, q) = SA[3 * p + q];
        Mm(p, q) = Mi[3 * p + q];
        R(p, q) = rA[3 * p + q];
      }
    const Eigen::Matrix3d G = R * S * Mm * R.transpose();
    const double gs = G.cwiseAbs().maxCoeff();
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) EXPECT_NEAR(Gl[3 * p + q], G(p, q), 1e-12 * gs);
  }
}

// The symmetric form's first pass: T = sum u (x) g (u in the lab frame, g the body-frame
// weights) from the bond's row, so that T R^T = R S R^T with S = sum u (x) g in the body
// frame of each end (u = R^T D - h n for A, -(R_B^T D - h n_B) for B); the row holds the
// record's weights, reference vectors and orientation; a broken facet and an end without
// valid weights are counted, not summed.
TEST(RBSNKernel, SymmetricSumsAreTheBodyFrameSums)
{
  Pair P(0.3, 0.8);
  for (int k = 0; k < 3; k++) {
    P.rec[REC_PA + k] += 1e-3 * (k + 1);
    P.rec[REC_PB + k] -= 7e-4 * (k + 2);
    P.rec[REC_GA + k] = 0.3 + 0.1 * k;
    P.rec[REC_GB + k] = -0.2 + 0.15 * k;
  }
  P.rec[REC_GOKA] = P.rec[REC_GOKB] = 1.0;
  using namespace lsq::sym;
  double row[NSROW];
  make_row(P.rec, nullptr, nullptr, -1.0, row);
  EXPECT_EQ(row[SR_SIGN], -1.0);
  EXPECT_EQ(row[SR_OK], 3.0);
  for (int k = 0; k < 3; k++) {
    EXPECT_EQ(row[SR_GA + k], P.rec[REC_GA + k]);
    EXPECT_EQ(row[SR_GB + k], P.rec[REC_GB + k]);
    EXPECT_EQ(row[SR_MA + k], P.rec[REC_H] * P.rec[REC_N + k]);
    EXPECT_EQ(row[SR_MB + k], P.rec[REC_H] * P.rec[REC_NB + k]);
  }
  std::mt19937 gen(13);
  for (int trial = 0; trial < 20; trial++) {
    const Pose ps = random_pose(P, gen, 1e-2, 1e-4);
    const double *rA = ps.rA, *rB = ps.rB;
    double uA[3], uB[3];
    lsq::nucleus_jumps(P.rec, ps.xA.data(), ps.xB.data(), rA, rB, uA, uB);
    Eigen::Matrix3d SA, SB, RA, RB;
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        SA(p, q) = uA[p] * P.rec[REC_GA + q];
        SB(p, q) = uB[p] * P.rec[REC_GB + q];
        RA(p, q) = rA[3 * p + q];
        RB(p, q) = rB[3 * p + q];
      }
    const Eigen::Matrix3d LA = RA * SA * RA.transpose(), LB = RB * SB * RB.transpose();
    const double scale = std::max(LA.cwiseAbs().maxCoeff(), LB.cwiseAbs().maxCoeff());
    ASSERT_GT(scale, 0.0);

    double NA[3], NB[3];
    record_nuclei(P.rec, ps.xA.data(), ps.xB.data(), rA, rB, NA, NB);
    for (int k = 0; k < 3; k++) {
      double na = ps.xA[k], nb = ps.xB[k];
      for (int j = 0; j < 3; j++) {
        na += rA[3 * k + j] * P.rec[REC_PA + j];
        nb += rB[3 * k + j] * P.rec[REC_PB + j];
      }
      EXPECT_NEAR(NA[k], na, 1e-14);
      EXPECT_NEAR(NB[k], nb, 1e-14);
    }
    double accA[NACC1] = {0}, accB[NACC1] = {0}, GA[9], GB[9];
    tally(row, true, true, NA, NB, rA, rB, accA, accB);
    lab_sums(accA, rA, GA);
    lab_sums(accB, rB, GB);
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        EXPECT_NEAR(GA[3 * p + q], LA(p, q), 1e-12 * scale);
        EXPECT_NEAR(GB[3 * p + q], LB(p, q), 1e-12 * scale);
      }
    EXPECT_EQ(accA[ACC_BAD], 0.0);
    // each end alone: the same sums, bit for bit
    double a1[NACC1] = {0}, b1[NACC1] = {0};
    tally(row, true, true, NA, NB, rA, rB, a1, nullptr);
    tally(row, true, true, NA, NB, rA, rB, nullptr, b1);
    for (int k = 0; k < NACC1; k++) {
      EXPECT_EQ(a1[k], accA[k]);
      EXPECT_EQ(b1[k], accB[k]);
    }
    // a broken facet is counted and not summed
    double br[NSROW], a2[NACC1] = {0}, b2[NACC1] = {0};
    for (int k = 0; k < NSROW; k++) br[k] = row[k];
    br[SR_STATE] = 1.0;
    tally(br, true, true, NA, NB, rA, rB, a2, b2);
    EXPECT_EQ(a2[ACC_BROKEN], 1.0);
    EXPECT_EQ(b2[ACC_BROKEN], 1.0);
    EXPECT_EQ(a2[0], 0.0);
    // ... an end without weights, or a partner outside the group, counted as such
    double nw[NSROW], a3[NACC1] = {0}, b3[NACC1] = {0};
    double rec2[REC_SIZE];
    for (int k = 0; k < REC_SIZE; k++) rec2[k] = P.rec[k];
    rec2[REC_GOKB] = 0.0;
    make_row(rec2, nullptr, nullptr, 1.0, nw);
    tally(nw, true, true, NA, NB, rA, rB, a3, b3);
    EXPECT_EQ(a3[0], accA[0]);
    EXPECT_EQ(b3[ACC_BAD], 1.0);
    EXPECT_EQ(b3[0], 0.0);
    double a4[NACC1] = {0}, b4[NACC1] = {0};
    tally(row, true, false, NA, NB, rA, rB, a4, b4);
    EXPECT_EQ(a4[ACC_BAD], 1.0);
    EXPECT_EQ(b4[ACC_BAD], 0.0);
    EXPECT_EQ(a4[0], 0.0);
  }
}

// Fix fictitious-stress (force average) makes D from each grain's nucleus in the lab
// frame, X = x + R p, p one record's nucleus offset, and adds back per grain R C for the
// offsets delta = p - p_rec of the other records (LDEM::lsq, "Grain nuclei").  The sums
// are those of the records' own offsets: to round-off while the relative rotation of the
// two grains is the reference one (any rigid motion), and off by the relative rotation
// times |delta| otherwise; without C they would be off by |delta| itself.
TEST(RBSNKernel, GrainNucleiSumsAreTheRecordSums)
{
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto rot = [&](double angle) {
    return Eigen::AngleAxisd(angle * U(gen), Eigen::Vector3d(U(gen), U(gen), U(gen)).normalized())
        .toRotationMatrix();
  };
  auto quat = [](const Eigen::Matrix3d &R, double *q, double *r) {
    const Eigen::Quaterniond e(R);
    q[0] = e.w(); q[1] = e.x(); q[2] = e.y(); q[3] = e.z();
    rbsn::quat_to_mat(q, r);
  };
  const double h = 0.012, area = 2.4e-5, delta = 1e-11 * h;
  for (int trial = 0; trial < 20; trial++) {
    // reference state: two grains in general orientations, nuclei off the centres
    const Eigen::Matrix3d RA0 = rot(3.0), RB0 = rot(3.0);
    double qA0[4], qB0[4], rA0[9], rB0[9];
    quat(RA0, qA0, rA0);
    quat(RB0, qB0, rB0);
    const Eigen::Vector3d n = Eigen::Vector3d(U(gen), U(gen), U(gen)).normalized();
    Eigen::Vector3d s = n.unitOrthogonal();
    const Eigen::Vector3d nucA(U(gen) * h, U(gen) * h, U(gen) * h);
    const Eigen::Vector3d xA0 = nucA + 0.2 * h * Eigen::Vector3d(U(gen), U(gen), U(gen));
    const Eigen::Vector3d xB0 = nucA + h * n + 0.2 * h * Eigen::Vector3d(U(gen), U(gen), U(gen));
    const Eigen::Vector3d c = nucA + 0.5 * h * n + 0.1 * h * s;
    double rec[REC_SIZE];
    rbsn_make_record(area, c.data(), n.data(), s.data(), 1e-11, 2e-11, 3e-12, h, xA0.data(),
                     xB0.data(), rA0, rB0, qA0, qB0, rec, nucA.data());
    // the grains' nuclei: the record's offsets moved by delta (as another record's would be)
    double pa[3], pb[3];
    for (int k = 0; k < 3; k++) {
      pa[k] = rec[REC_PA + k] + delta * U(gen);
      pb[k] = rec[REC_PB + k] + delta * U(gen);
    }
    double Ca[9] = {0}, Cb[9] = {0};
    lsq::tally_bond_c(rec, pa, pb, Ca, Cb);

    for (double tilt : {0.0, 1e-3}) {
      // now: a rigid motion of both, B also tilted and shifted
      const Eigen::Matrix3d Rall = rot(3.0), Rt = rot(tilt);
      const Eigen::Matrix3d RA = Rall * RA0, RB = Rall * Rt * RB0;
      double qA[4], qB[4], rA[9], rB[9];
      quat(RA, qA, rA);
      quat(RB, qB, rB);
      const Eigen::Vector3d o = h * Eigen::Vector3d(U(gen), U(gen), U(gen));
      const Eigen::Vector3d xA = Rall * xA0 + o;
      const Eigen::Vector3d xB = Rall * xB0 + o + 1e-4 * h * Eigen::Vector3d(U(gen), U(gen), U(gen));
      double TA[9] = {0}, TB[9] = {0};
      lsq::tally_bond(rec, xA.data(), xB.data(), rA, rB, nullptr, TA, TB);
      double XA[3], XB[3], nla[3], v[3];
      rbsn::matvec(rA, pa, v);
      for (int k = 0; k < 3; k++) XA[k] = xA[k] + v[k];
      rbsn::matvec(rB, pb, v);
      for (int k = 0; k < 3; k++) XB[k] = xB[k] + v[k];
      rbsn::matvec(rA, rec + REC_N, nla);
      double TA2[9] = {0}, TB2[9] = {0};
      lsq::tally_bond_nuclei(rec, XA, XB, rB, nla, TA2, TB2);
      // the same sums from the record's tally row (the one-line copy the pass that makes
      // only the sums reads): bit for bit, each end alone too
      double trow[lsq::NTAL], TA3[9] = {0}, TB3[9] = {0}, TA4[9] = {0}, TB4[9] = {0};
      lsq::tally_row(rec, trow);
      lsq::tally_row_nuclei(trow, XA, XB, rA, rB, TA3, TB3);
      lsq::tally_row_nuclei(trow, XA, XB, rA, rB, TA4, nullptr);
      lsq::tally_row_nuclei(trow, XA, XB, rA, rB, nullptr, TB4);
      for (int k = 0; k < 9; k++) {
        EXPECT_EQ(TA3[k], TA2[k]);
        EXPECT_EQ(TB3[k], TB2[k]);
        EXPECT_EQ(TA4[k], TA2[k]);
        EXPECT_EQ(TB4[k], TB2[k]);
      }
      double scale = 0.0, off = 0.0, err = 0.0;
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          double ca = 0.0, cb = 0.0;
          for (int r = 0; r < 3; r++) {
            ca += rA[3 * p + r] * Ca[3 * r + q];
            cb += rB[3 * p + r] * Cb[3 * r + q];
          }
          const int k = 3 * p + q;
          scale = std::max({scale, std::abs(TA[k]), std::abs(TB[k])});
          off = std::max({off, std::abs(TA2[k] - TA[k]), std::abs(TB2[k] - TB[k])});
          err = std::max({err, std::abs(TA2[k] + ca - TA[k]), std::abs(TB2[k] + cb - TB[k])});
        }
      ASSERT_GT(scale, 0.0);
      // the offsets matter without C (|delta| A), with C only round-off of D (|x| ~ h) and
      // the tilt times |delta|
      EXPECT_GT(off, 0.1 * delta * area);
      EXPECT_LT(err, 1e-15 * h * area + 2.0 * tilt * delta * area) << "tilt " << tilt;
      EXPECT_LT(err, 1e-3 * off);

      // the symmetric form: the row's reference vectors take up the offsets (weights A n
      // here, so that its sums are the least-squares T): the sums from the grains' nuclei
      // are those from the records' offsets, to the same bounds
      {
        using namespace lsq::sym;
        double srec[REC_SIZE];
        for (int k = 0; k < REC_SIZE; k++) srec[k] = rec[k];
        for (int k = 0; k < 3; k++) {
          srec[REC_GA + k] = area * rec[REC_N + k];
          srec[REC_GB + k] = area * rec[REC_NB + k];
        }
        srec[REC_GOKA] = srec[REC_GOKB] = 1.0;
        double da[3], db[3], r0[NSROW], r1[NSROW], NA[3], NB[3];
        for (int k = 0; k < 3; k++) {
          da[k] = pa[k] - rec[REC_PA + k];
          db[k] = pb[k] - rec[REC_PB + k];
        }
        make_row(srec, nullptr, nullptr, 1.0, r0);
        make_row(srec, da, db, 1.0, r1);
        record_nuclei(srec, xA.data(), xB.data(), rA, rB, NA, NB);
        double SA0[NACC1] = {0}, SB0[NACC1] = {0}, SA1[NACC1] = {0}, SB1[NACC1] = {0},
               SA2[NACC1] = {0}, SB2[NACC1] = {0};
        tally(r0, true, true, NA, NB, rA, rB, SA0, SB0);    // the records' nuclei
        tally(r1, true, true, XA, XB, rA, rB, SA1, SB1);    // the grains', offsets taken up
        tally(r0, true, true, XA, XB, rA, rB, SA2, SB2);    // the grains', offsets ignored
        double soff = 0.0, serr = 0.0;
        for (int k = 0; k < 9; k++) {
          EXPECT_NEAR(SA0[k], TA[k], 1e-15 * h * area);    // (round-off of D)
          EXPECT_NEAR(SB0[k], -TB[k], 1e-15 * h * area);    // (B's u from B's side)
          soff = std::max({soff, std::abs(SA2[k] - SA0[k]), std::abs(SB2[k] - SB0[k])});
          serr = std::max({serr, std::abs(SA1[k] - SA0[k]), std::abs(SB1[k] - SB0[k])});
        }
        EXPECT_GT(soff, 0.1 * delta * area);
        EXPECT_LT(serr, 1e-15 * h * area + 2.0 * tilt * delta * area) << "tilt " << tilt;
        EXPECT_LT(serr, 1e-3 * soff);
        // and its least-squares sums (the sums of the grains without shared weights) from
        // the same rows: the records' sums, to the same bounds
        double LA0[9] = {0}, LB0[9] = {0}, LA1[9] = {0}, LB1[9] = {0};
        tally_lsq(r0, srec, NA, NB, rA, rB, LA0, LB0);
        tally_lsq(r1, srec, XA, XB, rA, rB, LA1, LB1);
        double lerr = 0.0;
        for (int k = 0; k < 9; k++) {
          EXPECT_NEAR(LA0[k], TA[k], 1e-15 * h * area);
          EXPECT_NEAR(LB0[k], TB[k], 1e-15 * h * area);
          lerr = std::max({lerr, std::abs(LA1[k] - TA[k]), std::abs(LB1[k] - TB[k])});
        }
        EXPECT_LT(lerr, 1e-15 * h * area + 2.0 * tilt * delta * area) << "tilt " << tilt;
        // slivers yes: the first pass makes the least-squares sums of the flagged ends from
        // its own u, bit for bit those of tally_lsq, and leaves its shared sums as they are
        for (int flags = 0; flags < 4; flags++) {
          double rl[NSROW_LS], FA[NACC] = {0}, FB[NACC] = {0};
          make_row(srec, da, db, 1.0, rl);
          set_row_lsq(srec, flags, rl);
          tally(rl, true, true, XA, XB, rA, rB, FA, FB);
          for (int k = 0; k < NACC1; k++) {
            EXPECT_EQ(FA[k], SA1[k]);
            EXPECT_EQ(FB[k], SB1[k]);
          }
          for (int k = 0; k < 9; k++) {
            EXPECT_EQ(FA[ACC_S + k], (flags & 1) ? LA1[k] : 0.0) << "flags " << flags;
            EXPECT_EQ(FB[ACC_S + k], (flags & 2) ? LB1[k] : 0.0) << "flags " << flags;
          }
          for (int k = ACC_S + 9; k < NACC; k++) EXPECT_EQ(FA[k] + FB[k], 0.0);
        }
      }
    }
  }
}
