// Transversely isotropic elasticity (src/LDEM/ldem_ti.h): closed-form stiffness against the
// inverted compliance, the coordinate-free form at any orientation against a rotated
// tensor, positive-definiteness checks, the apparent modulus against an independently computed table.
#include "ldem_ti.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>

using namespace LDEM;

namespace {
const TIConstants PL = {30e9, 70e9, 20e9, 0.2, 0.3};       // the paper's point-load material
const TIConstants ASAN = {54.4e9, 68.3e9, 17.1e9, 0.2, 0.3};

// Voigt (11 22 33 23 31 12, engineering shear) stiffness in the material frame
Eigen::Matrix<double, 6, 6> voigt_stiffness(const TIConstants &c)
{
  Eigen::Matrix<double, 6, 6> S = Eigen::Matrix<double, 6, 6>::Zero();
  const double G23 = c.E2 / (2 * (1 + c.nu23));
  S(0, 0) = 1 / c.E1;
  S(1, 1) = S(2, 2) = 1 / c.E2;
  S(0, 1) = S(1, 0) = S(0, 2) = S(2, 0) = -c.nu12 / c.E1;
  S(1, 2) = S(2, 1) = -c.nu23 / c.E2;
  S(3, 3) = 1 / G23;
  S(4, 4) = S(5, 5) = 1 / c.G12;
  return S.inverse();
}
}    // namespace

TEST(TIElasticity, ClosedFormMatchesInvertedCompliance)
{
  for (const TIConstants &c : {PL, ASAN}) {
    const TIStiffness k = ti_stiffness(c);
    const auto C = voigt_stiffness(c);
    EXPECT_NEAR(k.C11, C(0, 0), 1e-6 * C(0, 0));
    EXPECT_NEAR(k.C12, C(0, 1), 1e-6 * C(0, 0));
    EXPECT_NEAR(k.C22, C(1, 1), 1e-6 * C(0, 0));
    EXPECT_NEAR(k.C23, C(1, 2), 1e-6 * C(0, 0));
    EXPECT_NEAR(k.G23, C(3, 3), 1e-6 * C(0, 0));
  }
  // reference numbers (GPa) for the point-load material, computed independently (numpy)
  const TIStiffness k = ti_stiffness(PL);
  EXPECT_NEAR(k.C11 / 1e9, 40.909, 1e-3);
  EXPECT_NEAR(k.C12 / 1e9, 27.273, 1e-3);
  EXPECT_NEAR(k.C22 / 1e9, 95.105, 1e-3);
  EXPECT_NEAR(k.C23 / 1e9, 41.259, 1e-3);
  EXPECT_NEAR(ti_max_longitudinal(k) / 1e9, 95.105, 1e-3);
  EXPECT_NEAR(ti_max_longitudinal(ti_stiffness(ASAN)) / 1e9, 83.228, 1e-3);
}

TEST(TIElasticity, CoordinateFreeFormAtAnyOrientation)
{
  const TIConstants c = PL;
  const TIStiffness k = ti_stiffness(c);
  const auto Cv = voigt_stiffness(c);
  const int vi[3][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}};
  for (double deg : {0.0, 17.0, 30.0, 60.0, 90.0, 133.0}) {
    const double th = deg * M_PI / 180.0;
    const Eigen::Vector3d a(std::sin(th) * std::cos(0.7), std::sin(th) * std::sin(0.7), std::cos(th));
    // material frame: e1 = a
    Eigen::Vector3d t = a.cross(std::fabs(a[0]) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
    Eigen::Matrix3d Q;
    Q.col(0) = a;
    Q.col(1) = t;
    Q.col(2) = a.cross(t);
    Eigen::Matrix3d eps;
    eps << 1e-4, 2e-5, -3e-5, 2e-5, -5e-5, 4e-5, -3e-5, 4e-5, 7e-5;
    // reference: sigma' = C' : eps' in the material frame, rotated back
    const Eigen::Matrix3d em = Q.transpose() * eps * Q;
    Eigen::Matrix3d sm = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) {
            // Voigt with engineering shear: summing e_pq and e_qp gives the 2 e_pq of gamma
            sm(i, j) += Cv(vi[i][j], vi[p][q]) * em(p, q);
          }
    const Eigen::Matrix3d want = Q * sm * Q.transpose();
    double e[9], s[9];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) e[3 * i + j] = eps(i, j);
    ti_stress(k, a.data(), e, 0.0, s);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) EXPECT_NEAR(s[3 * i + j], want(i, j), 1e-9 * want.norm()) << deg;
    // with a lattice part: sigma_f = C:eps - E_R eps
    ti_stress(k, a.data(), e, 45e9, s);
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        EXPECT_NEAR(s[3 * i + j], want(i, j) - 45e9 * eps(i, j), 1e-9 * want.norm());
  }
}

TEST(TIElasticity, PositiveDefinitenessChecks)
{
  EXPECT_EQ(ti_check(PL), "");
  EXPECT_EQ(ti_check(ASAN), "");
  TIConstants c = PL;
  c.nu12 = 0.6;    // limit sqrt((1 - 0.3) 30 / 140) = 0.387
  EXPECT_NE(ti_check(c).find("1 - nu23 - 2 nu12^2 E2/E1"), std::string::npos);
  c = PL;
  c.nu23 = 1.0;
  EXPECT_NE(ti_check(c).find("nu23"), std::string::npos);
  c = PL;
  c.G12 = -1.0;
  EXPECT_NE(ti_check(c).find("G12"), std::string::npos);
  c = PL;
  c.nu12 = 0.98 * std::sqrt(0.7 * 30.0 / 140.0);
  EXPECT_EQ(ti_check(c), "");
  EXPECT_NEAR(ti_nu12_fraction(c), 0.98, 1e-12);
  // the smallest eigenvalue of the Voigt stiffness is positive exactly when the check passes
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(voigt_stiffness(c));
  EXPECT_GT(es.eigenvalues()[0], 0.0);
}

TEST(TIElasticity, ApparentModulusTable)
{
  // physics brief 4.4, Asan gneiss, beta from the normal in 15-degree steps (GPa)
  const double want[7] = {54.40, 51.91, 47.98, 47.53, 52.71, 62.41, 68.30};
  for (int i = 0; i < 7; i++)
    EXPECT_NEAR(ti_apparent_modulus(ASAN, i * 15.0 * M_PI / 180.0) / 1e9, want[i], 0.006);
}

TEST(TIElasticity, AcousticTractionMatchesStressOfRankOneGradient)
{
  // ti_acoustic(a, n, v) must be ((C - E_R I) : sym(v n)) . n, and symmetric in v (the
  // acoustic tensor of a symmetric stiffness is symmetric): checked against ti_stress
  for (const TIConstants &c : {PL, ASAN}) {
    const TIStiffness k = ti_stiffness(c);
    for (int trial = 0; trial < 20; trial++) {
      const double t1 = 0.37 * trial, t2 = 1.3 * trial + 0.2, t3 = 0.71 * trial + 1.1;
      const Eigen::Vector3d a = Eigen::Vector3d(std::sin(t1), std::cos(t1) * std::sin(t2), std::cos(t2)).normalized();
      const Eigen::Vector3d n = Eigen::Vector3d(std::cos(t3), std::sin(t3) * std::cos(t1), -std::sin(t2)).normalized();
      const Eigen::Vector3d v(1e-4 * std::sin(t2 + 0.3), -2e-4 * std::cos(t3), 0.5e-4 * std::sin(t1 - 1.0));
      const Eigen::Vector3d w(-0.3e-4, 1.2e-4 * std::sin(t3), 0.8e-4);
      for (double eref : {0.0, 30e9, 70e9}) {
        double e[9], s[9], out[3];
        for (int i = 0; i < 3; i++)
          for (int j = 0; j < 3; j++) e[3 * i + j] = 0.5 * (v[i] * n[j] + n[i] * v[j]);
        ti_stress(k, a.data(), e, eref, s);
        ti_acoustic(k, a.data(), n.data(), v.data(), eref, out);
        for (int i = 0; i < 3; i++) {
          const double want = s[3 * i] * n[0] + s[3 * i + 1] * n[1] + s[3 * i + 2] * n[2];
          EXPECT_NEAR(out[i], want, 1e-12 * k.C22 * v.norm());
        }
        double ow[3];
        ti_acoustic(k, a.data(), n.data(), w.data(), eref, ow);
        const double wQv = w[0] * out[0] + w[1] * out[1] + w[2] * out[2];
        const double vQw = v[0] * ow[0] + v[1] * ow[1] + v[2] * ow[2];
        EXPECT_NEAR(wQv, vQw, 1e-12 * k.C22 * v.norm() * w.norm());
      }
    }
  }
}

TEST(TIElasticity, SmallestKelvinEigenvalue)
{
  // against the eigenvalues of the Mandel (Kelvin) matrix: Voigt with sqrt2 on the
  // normal-shear blocks and 2 on the shear-shear block (engineering shear)
  const TIConstants STRONG = {10e9, 100e9, 5e9, 0.1, 0.3};
  for (const TIConstants &c : {PL, ASAN, STRONG}) {
    Eigen::Matrix<double, 6, 6> M = voigt_stiffness(c);
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) M(i, j) *= (i < 3 ? 1.0 : std::sqrt(2.0)) * (j < 3 ? 1.0 : std::sqrt(2.0));
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(M);
    EXPECT_NEAR(ti_min_eigenvalue(ti_stiffness(c)), es.eigenvalues()(0),
                1e-9 * es.eigenvalues()(5));
  }
  // independent numbers (GPa; numpy on the 9 x 9 tensor): 2 G12 for Asan gneiss
  EXPECT_NEAR(ti_min_eigenvalue(ti_stiffness(ASAN)) / 1e9, 34.2, 1e-9);
  EXPECT_NEAR(ti_min_eigenvalue(ti_stiffness(STRONG)) / 1e9, 9.79, 5e-3);
}
