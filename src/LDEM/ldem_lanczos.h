/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   The small pieces of the stiffness check of fix fictitious-stress: the
   extreme eigenvalues of the symmetric tridiagonal matrix that the Lanczos
   iteration builds (diagonal alpha[0..m), off-diagonal beta[0..m-1)), by
   bisection on the Sturm sequence count, and a reproducible start vector
   (a component depends only on the grain's ID, so the iteration is the
   same on any number of ranks).  Header-only, no LAMMPS.
------------------------------------------------------------------------- */

#ifndef LDEM_LANCZOS_H
#define LDEM_LANCZOS_H

#include <cmath>
#include <cstdint>

namespace LDEM {
namespace lanczos {

  // number of eigenvalues of the tridiagonal matrix below x (Sturm count of the
  // LDL^T pivots of T - x I)
  inline int count_below(const double *alpha, const double *beta, int m, double x)
  {
    int n = 0;
    double d = 1.0;
    for (int k = 0; k < m; k++) {
      const double b2 = k ? beta[k - 1] * beta[k - 1] : 0.0;
      d = alpha[k] - x - (k ? b2 / d : 0.0);
      if (d == 0.0) d = -1e-300;    // x is an eigenvalue of the leading block: perturb
      if (d < 0.0) n++;
    }
    return n;
  }

  // the j-th smallest eigenvalue (j = 0 ... m-1), to a relative 1e-14 of the spread
  inline double eigenvalue(const double *alpha, const double *beta, int m, int j)
  {
    // Gershgorin bounds
    double lo = alpha[0], hi = alpha[0];
    for (int k = 0; k < m; k++) {
      const double r = (k ? std::fabs(beta[k - 1]) : 0.0) + (k + 1 < m ? std::fabs(beta[k]) : 0.0);
      lo = std::fmin(lo, alpha[k] - r);
      hi = std::fmax(hi, alpha[k] + r);
    }
    const double tol = 1e-14 * std::fmax(std::fabs(lo), std::fabs(hi));
    for (int it = 0; it < 200 && hi - lo > tol; it++) {
      const double mid = 0.5 * (lo + hi);
      if (count_below(alpha, beta, m, mid) > j)
        hi = mid;
      else
        lo = mid;
    }
    return 0.5 * (lo + hi);
  }

  // a start-vector component in [-1, 1) from the grain ID and the component (splitmix64)
  inline double start_component(std::int64_t tag, int k)
  {
    std::uint64_t z = (std::uint64_t) tag * 6u + (std::uint64_t) k + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (double) (z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  }

}    // namespace lanczos
}    // namespace LDEM

#endif
