// The pieces of the stiffness check of fix fictitious-stress (src/LDEM/ldem_lanczos.h):
// extreme eigenvalues of a symmetric tridiagonal matrix by Sturm bisection, and the
// start vector that makes the Lanczos iteration independent of the decomposition.
#include "ldem_lanczos.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

using namespace LDEM::lanczos;

TEST(Lanczos, LaplacianEigenvalues)
{
  // tridiag(-1, 2, -1) of size m: 2 - 2 cos(k pi / (m + 1)), k = 1 ... m
  for (int m : {1, 2, 7, 60}) {
    std::vector<double> a(m, 2.0), b(m > 1 ? m - 1 : 1, -1.0);
    for (int j = 0; j < m; j++) {
      const double want = 2.0 - 2.0 * std::cos((j + 1) * M_PI / (m + 1));
      EXPECT_NEAR(eigenvalue(a.data(), b.data(), m, j), want, 1e-13) << m << " " << j;
    }
    EXPECT_EQ(count_below(a.data(), b.data(), m, 0.0), 0);
    EXPECT_EQ(count_below(a.data(), b.data(), m, 4.0), m);
  }
}

TEST(Lanczos, IndefiniteAndScaled)
{
  // shifted and scaled: eigenvalues s (2 - 2 cos) - c, some negative; and a matrix with a
  // zero off-diagonal (two blocks), whose eigenvalues are those of the blocks
  const int m = 9;
  const double s = 3.7e12, c = 1.1e12;
  std::vector<double> a(m, 2.0 * s - c), b(m - 1, -s);
  for (int j = 0; j < m; j++)
    EXPECT_NEAR(eigenvalue(a.data(), b.data(), m, j),
                s * (2.0 - 2.0 * std::cos((j + 1) * M_PI / (m + 1))) - c, 1e-13 * s);
  EXPECT_LT(eigenvalue(a.data(), b.data(), m, 0), 0.0);
  const double a2[3] = {5.0, -2.0, 1.0}, b2[2] = {0.0, 0.0};
  EXPECT_NEAR(eigenvalue(a2, b2, 3, 0), -2.0, 1e-13);
  EXPECT_NEAR(eigenvalue(a2, b2, 3, 1), 1.0, 1e-13);
  EXPECT_NEAR(eigenvalue(a2, b2, 3, 2), 5.0, 1e-13);
}

TEST(Lanczos, StartVectorIsReproducibleAndSpread)
{
  std::set<double> seen;
  double mean = 0.0, sq = 0.0;
  const int n = 6000;
  for (int t = 1; t <= n / 6; t++)
    for (int k = 0; k < 6; k++) {
      const double v = start_component(t, k);
      EXPECT_EQ(v, start_component(t, k));
      EXPECT_GE(v, -1.0);
      EXPECT_LT(v, 1.0);
      seen.insert(v);
      mean += v / n;
      sq += v * v / n;
    }
  EXPECT_EQ((int) seen.size(), n);    // no repeats across grains and components
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(sq, 1.0 / 3.0, 0.03);    // uniform on [-1, 1)
}
