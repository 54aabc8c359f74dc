// Facet-bond fracture (src/LDEM/ldem_fracture.h): Eq. 1 and 2 with the equal-area disk,
// driven through the RBSN kernel, and the frictional contact that a broken facet becomes.
#include "ldem_fracture.h"
#include "ldem_rbsn.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace LDEM;

namespace {

// grain A at the origin, B at (h, 0, 0); facet: rectangle a x b at x = h/2
struct Facet {
  double h = 0.008, a = 0.005, b = 0.004, E = 60e9;
  double rec[REC_SIZE];
  FractureParams fp{14.5e6, 59.8e6, std::tan(21.9 * M_PI / 180.0)};
  ContactParams cp{1.5e9, 1.5e9, std::tan(18.0 * M_PI / 180.0)};
  double A() const { return a * b; }
  Facet()
  {
    const double s[3] = {0, 1, 0}, n[3] = {1, 0, 0}, c[3] = {h / 2, 0, 0};
    const double xA[3] = {0, 0, 0}, xB[3] = {h, 0, 0};
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, q[4] = {1, 0, 0, 0};
    rbsn_make_record(A(), c, n, s, a * a * a * b / 12, a * b * b * b / 12, 0.0, h, xA, xB, I, I, q,
                     q, rec);
  }
  // B translated by u and turned by the small rotation vector th (about its centre)
  BondState spring(const double *u, const double *th = nullptr) const
  {
    const double xA[3] = {0, 0, 0}, xB[3] = {h + u[0], u[1], u[2]};
    double qA[4] = {1, 0, 0, 0}, qB[4] = {1, 0, 0, 0};
    if (th) {
      const double ang = std::sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
      if (ang > 0) {
        qB[0] = std::cos(ang / 2);
        for (int k = 0; k < 3; k++) qB[1 + k] = std::sin(ang / 2) * th[k] / ang;
      }
    }
    double RA[9], RB[9], F[3], TA[3], TB[3];
    rbsn::quat_to_mat(qA, RA);
    rbsn::quat_to_mat(qB, RB);
    BondState st;
    rbsn_bond(rec, E, 1.0, xA, xB, RA, RB, qA, qB, F, TA, TB, &st);
    return st;
  }
  int mode(const BondState &st) const
  {
    return fracture::check(fp, A(), st.Fn, st.Fs, st.Ft, st.Mn, st.Ms, st.Mt);
  }
  // contact force (lab) of the broken facet with B translated by u
  void contact(const double *u, double *F)
  {
    const double xA[3] = {0, 0, 0}, xB[3] = {h + u[0], u[1], u[2]};
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double TA[3], TB[3];
    rbsn_contact(rec, cp, xA, xB, I, I, F, TA, TB);
  }
  void break_here(const double *u, int m)
  {
    const BondState st = spring(u);
    rec[REC_STATE] = m;
    fracture::init_history(cp, st.dn, st.ds, st.dt, st.Fn, st.Fs, st.Ft, &rec[REC_GAP],
                           &rec[REC_SLIP], &rec[REC_SLIP + 1]);
  }
  double kn() const { return E * A() / h; }
};

}    // namespace

TEST(Fracture, ModeIOpeningBreaksAtSigmaTTimesArea)
{
  Facet f;
  const double dcrit = f.fp.sigma_t * f.A() / f.kn();
  const double below[3] = {0.999 * dcrit, 0, 0}, above[3] = {1.001 * dcrit, 0, 0};
  EXPECT_EQ(f.mode(f.spring(below)), BOND_INTACT);
  EXPECT_EQ(f.mode(f.spring(above)), BOND_BROKEN_TENSION);
  EXPECT_NEAR(f.spring(above).Fn, 1.001 * f.fp.sigma_t * f.A(), 1e-9 * f.fp.sigma_t * f.A());
  // pure compression never breaks in tension, nor (below c A) in shear
  const double comp[3] = {-50 * dcrit, 0, 0};
  EXPECT_EQ(f.mode(f.spring(comp)), BOND_INTACT);
}

TEST(Fracture, ModeIIShearUnderCompressionBreaksAtMohrCoulomb)
{
  Facet f;
  const double sn = 40e6;    // normal compression on the facet
  const double dn = -sn * f.A() / f.kn();
  const double tau_c = f.fp.c + sn * f.fp.tanphi;
  const double ks = f.kn();    // alpha = 1
  const double dcrit = tau_c * f.A() / ks;
  // shear along the in-plane diagonal: |F_sh| counts, not the components
  const double r = 1.0 / std::sqrt(2.0);
  const double below[3] = {dn, 0.999 * dcrit * r, 0.999 * dcrit * r};
  const double above[3] = {dn, 1.001 * dcrit * r, 1.001 * dcrit * r};
  EXPECT_EQ(f.mode(f.spring(below)), BOND_INTACT);
  EXPECT_EQ(f.mode(f.spring(above)), BOND_BROKEN_SHEAR);
  // without the compression the same shear breaks it (strength c only)
  const double free_[3] = {0, 0.999 * dcrit * r, 0.999 * dcrit * r};
  EXPECT_EQ(f.mode(f.spring(free_)), BOND_BROKEN_SHEAR);
  // tension does not raise the shear strength: <-sigma_n> = 0
  EXPECT_EQ(fracture::check(f.fp, f.A(), 0.5 * f.fp.sigma_t * f.A(), 0.999 * f.fp.c * f.A(), 0, 0,
                            0, 0),
            BOND_INTACT);
  EXPECT_EQ(fracture::check(f.fp, f.A(), 0.5 * f.fp.sigma_t * f.A(), 1.001 * f.fp.c * f.A(), 0, 0,
                            0, 0),
            BOND_BROKEN_SHEAR);
}

TEST(Fracture, BendingBreaksAtTheDiskMoment)
{
  Facet f;
  // equal-area disk: sigma = M R / I, R = sqrt(A / pi), I = pi R^4 / 4
  const double R = std::sqrt(f.A() / M_PI), I = M_PI * std::pow(R, 4) / 4;
  const double Mcrit = f.fp.sigma_t * I / R;
  // bending about z (facet axis t): M_t = E J_tt / h theta, J_tt = int y^2 dA? The kernel's
  // bending stiffness about the in-plane axis t = n x s = z is E Jss/h with s = y
  const double Jss = f.a * f.a * f.a * f.b / 12;
  const double th_crit = Mcrit / (f.E * Jss / f.h);
  const double zero[3] = {0, 0, 0};
  const double thb[3] = {0, 0, 0.999 * th_crit}, tha[3] = {0, 0, 1.001 * th_crit};
  const BondState sb = f.spring(zero, thb), sa = f.spring(zero, tha);
  EXPECT_NEAR(std::hypot(sa.Ms, sa.Mt), 1.001 * Mcrit, 1e-6 * Mcrit);
  EXPECT_EQ(f.mode(sb), BOND_INTACT);
  EXPECT_EQ(f.mode(sa), BOND_BROKEN_TENSION);
  // twist: tau = M R / J, J = pi R^4 / 2
  const double J = M_PI * std::pow(R, 4) / 2, Mn = f.fp.c * J / R;
  EXPECT_EQ(fracture::check(f.fp, f.A(), 0, 0, 0, 0.999 * Mn, 0, 0), BOND_INTACT);
  EXPECT_EQ(fracture::check(f.fp, f.A(), 0, 0, 0, 1.001 * Mn, 0, 0), BOND_BROKEN_SHEAR);
}

TEST(Fracture, BrokenFacetIsCompressionOnlyCoulombContact)
{
  Facet f;
  const double dcrit = f.fp.sigma_t * f.A() / f.kn();
  const double open[3] = {1.01 * dcrit, 0, 0};
  f.break_here(open, BOND_BROKEN_TENSION);
  EXPECT_EQ(f.rec[REC_GAP], 0.0);
  double F[3];
  // tension: nothing
  const double u1[3] = {2e-6, 3e-7, -1e-7};
  f.contact(u1, F);
  EXPECT_EQ(F[0], 0.0);
  EXPECT_EQ(F[1], 0.0);
  EXPECT_EQ(F[2], 0.0);
  // closing where it opened (the slip followed the faces while open): kc delta,
  // pushing A away from B, no shear
  const double delta = 2e-7;
  const double u2[3] = {-delta, 3e-7, -1e-7};
  f.contact(u2, F);
  EXPECT_NEAR(F[0], -f.cp.kc * delta, 1e-9 * f.cp.kc * delta);
  EXPECT_NEAR(F[1], 0.0, 1e-9);
  EXPECT_NEAR(F[2], 0.0, 1e-9);
  // sliding B far along y under that compression: |F_t| = mu N, dragging A along
  const double u3[3] = {-delta, 5e-6, -1e-7};
  f.contact(u3, F);
  EXPECT_NEAR(F[0], -f.cp.kc * delta, 1e-9 * f.cp.kc * delta);
  EXPECT_NEAR(F[1], f.cp.mu * f.cp.kc * delta, 1e-9 * f.cp.kc * delta);
  EXPECT_NEAR(F[2], 0.0, 1e-9);
  // sliding back a little: elastic unloading with kt from the slid state
  const double back = 1e-8;
  const double u4[3] = {-delta, 5e-6 - back, -1e-7};
  f.contact(u4, F);
  EXPECT_NEAR(F[1], f.cp.mu * f.cp.kc * delta - f.cp.kt * back, 1e-6 * f.cp.kc * delta);
  // the contact never pulls, whatever the history
  const double u5[3] = {1e-7, 0, 0};
  f.contact(u5, F);
  EXPECT_EQ(F[0], 0.0);
}

TEST(Fracture, ShearRuptureUnderCompressionKeepsTheNormalForce)
{
  Facet f;
  const double sn = 40e6, dn = -sn * f.A() / f.kn();
  const double ds = 1.2 * (f.fp.c + sn * f.fp.tanphi) * f.A() / f.kn();
  const double u[3] = {dn, ds, 0};
  ASSERT_EQ(f.mode(f.spring(u)), BOND_BROKEN_SHEAR);
  f.break_here(u, BOND_BROKEN_SHEAR);
  double F[3];
  f.contact(u, F);
  // continuous normal force; shear cut to mu N at once
  EXPECT_NEAR(F[0], -sn * f.A(), 1e-9 * sn * f.A());
  EXPECT_NEAR(F[1], f.cp.mu * sn * f.A(), 1e-9 * sn * f.A());
  // further compression is carried with kc
  const double u2[3] = {dn - 1e-8, ds, 0};
  f.contact(u2, F);
  EXPECT_NEAR(F[0], -sn * f.A() - f.cp.kc * 1e-8, 1e-9 * sn * f.A());
}

TEST(Fracture, FastCriterionAgreesWithTheFormula)
{
  // the bond loop's form (no roots, no divisions) against Eq. 1 and 2 as written
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const FractureParams p{14.5e6, 59.8e6, std::tan(21.9 * M_PI / 180.0)};
  int modes[3] = {0, 0, 0};
  for (int k = 0; k < 200000; k++) {
    const double A = 1e-5 * (1.0 + 9.0 * (0.5 + 0.5 * u(gen)));
    const double F = 2.0 * p.c * A, M = p.sigma_t * std::pow(A, 1.5) / 7.0;
    const double Fn = F * u(gen), Fs = F * u(gen), Ft = F * u(gen);
    const double Mn = M * u(gen), Ms = M * u(gen), Mt = M * u(gen);
    const int a = fracture::check(p, A, Fn, Fs, Ft, Mn, Ms, Mt);
    const int b = fracture::check_fast(p, 1.0 / A, 1.0 / (A * std::sqrt(A)), Fn, Fs, Ft, Mn, Ms, Mt);
    if (a != b) {
      // only where round-off decides: within 1e-12 of a threshold
      const double s1 = fracture::disk_sigma_max(A, Fn, Ms, Mt) / p.sigma_t - 1.0;
      const double s2 = fracture::disk_tau_max(A, Fs, Ft, Mn) /
                            (p.c + (Fn < 0 ? -Fn / A * p.tanphi : 0.0)) - 1.0;
      EXPECT_TRUE(std::fabs(s1) < 1e-12 || std::fabs(s2) < 1e-12) << k;
    }
    modes[a]++;
  }
  // the sample covers all three outcomes
  EXPECT_GT(modes[BOND_INTACT], 1000);
  EXPECT_GT(modes[BOND_BROKEN_TENSION], 1000);
  EXPECT_GT(modes[BOND_BROKEN_SHEAR], 1000);
}

TEST(Fracture, CheckOnTheTotalForceNeedsNoFacetFrame)
{
  // fix fictitious-stress adds a facet force Ff to a bond's spring force before the rupture
  // check; the bond loop keeps the spring's normal force, its shear force in the lab frame
  // (BondState::Tl) and the moment terms, and the check projects Ff on the normal alone.
  // Against projecting Ff on the facet frame (n, s, t), on random facets, displacements,
  // rotations and forces:
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const FractureParams p{14.5e6, 59.8e6, std::tan(21.9 * M_PI / 180.0)};
  const double h = 0.008, a = 0.005, b = 0.004, A = a * b, E = 60e9;
  int modes[3] = {0, 0, 0};
  for (int k = 0; k < 20000; k++) {
    double n[3] = {u(gen), u(gen), u(gen)}, r[3] = {u(gen), u(gen), u(gen)}, s[3];
    const double nn = std::sqrt(rbsn::dot(n, n));
    for (double &v : n) v /= nn;
    rbsn::cross(n, r, s);
    const double ss = std::sqrt(rbsn::dot(s, s));
    for (double &v : s) v /= ss;
    const double c[3] = {0.5 * h * n[0], 0.5 * h * n[1], 0.5 * h * n[2]};
    const double xA[3] = {0, 0, 0}, xB0[3] = {h * n[0], h * n[1], h * n[2]};
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, q0[4] = {1, 0, 0, 0};
    double rec[REC_SIZE];
    rbsn_make_record(A, c, n, s, a * a * a * b / 12, a * b * b * b / 12, 0.0, h, xA, xB0, I, I,
                     q0, q0, rec);
    // B moved by up to 2e-6 and turned by up to 1e-4 about an axis
    const double dcrit = 2e-6;
    const double xB[3] = {xB0[0] + dcrit * u(gen), xB0[1] + dcrit * u(gen),
                          xB0[2] + dcrit * u(gen)};
    double ax[3] = {u(gen), u(gen), u(gen)};
    const double an = std::sqrt(rbsn::dot(ax, ax)), ang = 1e-4 * u(gen);
    const double qB[4] = {std::cos(ang / 2), std::sin(ang / 2) * ax[0] / an,
                          std::sin(ang / 2) * ax[1] / an, std::sin(ang / 2) * ax[2] / an};
    double RB[9], F[3], TA[3], TB[3];
    rbsn::quat_to_mat(qB, RB);
    BondState st;
    rbsn_bond(rec, E, 1.0, xA, xB, I, RB, q0, qB, F, TA, TB, &st);
    FacetKinematics fk;
    facet_kinematics(rec, xA, xB, I, RB, fk);
    // the spring force is Fn n + Tl, Tl in the facet plane
    for (int m = 0; m < 3; m++)
      EXPECT_NEAR(F[m], st.Fn * fk.nl[m] + st.Tl[m], 1e-12 * (std::fabs(st.Fn) + 1.0));
    EXPECT_NEAR(rbsn::dot(st.Tl, fk.nl), 0.0,
                1e-12 * (std::fabs(st.Fs) + std::fabs(st.Ft) + 1.0));
    const double Fscale = 2.0 * p.c * A;
    const double Ff[3] = {Fscale * u(gen), Fscale * u(gen), Fscale * u(gen)};
    // in the facet frame
    const double Fn = st.Fn + rbsn::dot(Ff, fk.nl), Fs = st.Fs + rbsn::dot(Ff, fk.sl),
                 Ft = st.Ft + rbsn::dot(Ff, fk.tl);
    const double iA = 1.0 / A, iA15 = iA / std::sqrt(A);
    const int ref = fracture::check_fast(p, iA, iA15, Fn, Fs, Ft, st.Mn, st.Ms, st.Mt);
    // as check_deferred makes it
    double Fn_tot, T[3];
    const int got = fracture::check_total(p, iA, st.Fn, st.Tl,
                                          fracture::bend_term(iA15, st.Ms, st.Mt),
                                          fracture::twist_term(iA15, st.Mn), Ff, fk.nl, Fn_tot, T);
    EXPECT_NEAR(Fn_tot, Fn, 1e-12 * (std::fabs(Fn) + Fscale));
    if (got != ref) {
      const double s1 = fracture::disk_sigma_max(A, Fn, st.Ms, st.Mt) / p.sigma_t - 1.0;
      const double s2 = fracture::disk_tau_max(A, Fs, Ft, st.Mn) /
                            (p.c + (Fn < 0 ? -Fn / A * p.tanphi : 0.0)) - 1.0;
      EXPECT_TRUE(std::fabs(s1) < 1e-12 || std::fabs(s2) < 1e-12) << k;
    }
    EXPECT_NEAR(rbsn::dot(T, T), Fs * Fs + Ft * Ft, 1e-12 * (Fs * Fs + Ft * Ft + Fscale * Fscale));
    modes[ref]++;
  }
  EXPECT_GT(modes[BOND_INTACT], 500);
  EXPECT_GT(modes[BOND_BROKEN_TENSION], 500);
  EXPECT_GT(modes[BOND_BROKEN_SHEAR], 500);
}
