/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Transversely isotropic (TI) elasticity, header-only and free of LAMMPS.
   Index 1 = symmetry axis = normal a of the isotropy plane; 2, 3 in the
   plane.  nu12: strain along 2 under stress along 1 (eps2 = -nu12 s1/E1);
   nu23: in-plane; G23 = E2 / (2 (1 + nu23)).
   Stiffness in coordinate-free form (any orientation a):
     sigma = lam tr(e) I + 2 muT e + ac [(a.e.a) I + tr(e) a a]
             + bc (a.e.a) a a + 2 (muL - muT) (e a a + a a e)
   lam = C23, muT = G23, ac = C12 - C23, muL = G12,
   bc = C11 + C23 - 2 C12 - 4 G12 + 2 G23   (physics brief 4.1, 4.2).
------------------------------------------------------------------------- */

#ifndef LDEM_TI_H
#define LDEM_TI_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace LDEM {

struct TIConstants {
  double E1, E2, G12, nu12, nu23;
};

struct TIStiffness {
  double C11, C12, C22, C23, G12, G23;    // Voigt, material frame
  double lam, muT, ac, bc, muL;           // coordinate-free coefficients
};

/* Empty string if C is positive definite, else the condition that fails. */
inline std::string ti_check(const TIConstants &c)
{
  char buf[256];
  if (!(c.E1 > 0.0)) return "E1 must be positive";
  if (!(c.E2 > 0.0)) return "E2 must be positive";
  if (!(c.G12 > 0.0)) return "G12 must be positive";
  if (!(c.nu23 > -1.0 && c.nu23 < 1.0)) return "nu23 must lie in (-1, 1)";
  const double margin = 1.0 - c.nu23 - 2.0 * c.nu12 * c.nu12 * c.E2 / c.E1;
  if (!(margin > 0.0)) {
    snprintf(buf, sizeof(buf),
             "1 - nu23 - 2 nu12^2 E2/E1 = %.6g must be positive, i.e. |nu12| < "
             "sqrt((1 - nu23) E1 / (2 E2)) = %.6g",
             margin, std::sqrt((1.0 - c.nu23) * c.E1 / (2.0 * c.E2)));
    return buf;
  }
  return "";
}

/* fraction of the positive-definite limit of nu12 that nu12 reaches */
inline double ti_nu12_fraction(const TIConstants &c)
{
  return std::fabs(c.nu12) / std::sqrt((1.0 - c.nu23) * c.E1 / (2.0 * c.E2));
}

inline TIStiffness ti_stiffness(const TIConstants &c)
{
  TIStiffness k;
  const double nu21 = c.nu12 * c.E2 / c.E1;
  const double D = 1.0 - c.nu23 - 2.0 * c.nu12 * nu21;
  k.C11 = c.E1 * (1.0 - c.nu23) / D;
  k.C12 = c.E2 * c.nu12 / D;
  k.C22 = c.E2 * (1.0 - c.nu12 * nu21) / ((1.0 + c.nu23) * D);
  k.C23 = c.E2 * (c.nu23 + c.nu12 * nu21) / ((1.0 + c.nu23) * D);
  k.G12 = c.G12;
  k.G23 = 0.5 * (k.C22 - k.C23);
  k.lam = k.C23;
  k.muT = k.G23;
  k.ac = k.C12 - k.C23;
  k.muL = k.G12;
  k.bc = k.C11 + k.C23 - 2.0 * k.C12 - 4.0 * k.G12 + 2.0 * k.G23;
  return k;
}

/* sigma = C : eps for axis a (unit); eps and sigma as 3x3 row-major,
   minus eref * eps (the lattice part) when eref != 0 */
inline void ti_stress(const TIStiffness &k, const double *a, const double *e, double eref,
                      double *s)
{
  const double tr = e[0] + e[4] + e[8];
  double ea[3];
  for (int i = 0; i < 3; i++) ea[i] = e[3 * i] * a[0] + e[3 * i + 1] * a[1] + e[3 * i + 2] * a[2];
  const double aea = a[0] * ea[0] + a[1] * ea[1] + a[2] * ea[2];
  const double m = 2.0 * (k.muL - k.muT);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      const double d = i == j ? 1.0 : 0.0;
      s[3 * i + j] = k.lam * tr * d + (2.0 * k.muT - eref) * e[3 * i + j] +
          k.ac * (aea * d + tr * a[i] * a[j]) + k.bc * aea * a[i] * a[j] +
          m * (ea[i] * a[j] + a[i] * ea[j]);
    }
}

/* ((C - eref I) : sym(v (x) n)) . n for axis a and unit n: the traction on a plane of
   normal n produced by a displacement gradient v (x) n (the acoustic tensor of C - eref I
   applied to v), without forming the stress */
inline void ti_acoustic(const TIStiffness &k, const double *a, const double *n, const double *v,
                        double eref, double *out)
{
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  const double va = v[0] * a[0] + v[1] * a[1] + v[2] * a[2];
  const double na = n[0] * a[0] + n[1] * a[1] + n[2] * a[2];
  const double m = 2.0 * (k.muL - k.muT);
  const double h = 0.5 * (2.0 * k.muT - eref);
  const double cv = h + 0.5 * m * na * na;
  const double cn = k.lam * vn + h * vn + k.ac * va * na + 0.5 * m * va * na;
  const double ca = k.ac * vn * na + k.bc * va * na * na + 0.5 * m * (vn * na + va);
  for (int i = 0; i < 3; i++) out[i] = cv * v[i] + cn * n[i] + ca * a[i];
}

/* apparent Young's modulus at angle beta between the load and the normal */
inline double ti_apparent_modulus(const TIConstants &c, double beta)
{
  const double cb = std::cos(beta), sb = std::sin(beta);
  const double inv = cb * cb * cb * cb / c.E1 + sb * sb * sb * sb / c.E2 +
      (1.0 / c.G12 - 2.0 * c.nu12 / c.E1) * sb * sb * cb * cb;
  return 1.0 / inv;
}

/* largest longitudinal modulus n.C.n.n over directions n */
inline double ti_max_longitudinal(const TIStiffness &k)
{
  double best = 0.0;
  for (int i = 0; i <= 180; i++) {
    const double phi = 0.5 * M_PI * i / 180.0, c = std::cos(phi), s = std::sin(phi);
    const double M = k.C11 * c * c * c * c + k.C22 * s * s * s * s +
        2.0 * (k.C12 + 2.0 * k.G12) * s * s * c * c;
    if (M > best) best = M;
  }
  return best;
}

/* Smallest eigenvalue of C as a map of symmetric strains (Kelvin/Mandel form):
   the shear moduli 2 G12 and 2 G23 = C22 - C23, and the smaller root of the
   block [[C11, sqrt2 C12], [sqrt2 C12, C22 + C23]].  C - E_R I is positive
   semi-definite exactly when E_R is at most this value. */
inline double ti_min_eigenvalue(const TIStiffness &k)
{
  const double a = k.C11, b = std::sqrt(2.0) * k.C12, d = k.C22 + k.C23;
  const double root = 0.5 * (a + d) - std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  return std::min(std::min(2.0 * k.G12, k.C22 - k.C23), root);
}

}    // namespace LDEM

#endif
