/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   The per-bond pieces of the strain estimate of fix fictitious-stress
   (corotational least squares on the nucleus displacements, body frame of
   each grain) and of its facet force.  Shared by the fix and by the bond
   loop of bond_style rbsn/aniso, which computes them in its own pass over
   the bonds when the fix asks it to (the records, positions and rotations
   of a bond are then read once per step instead of three times).
   Header-only, no LAMMPS.
------------------------------------------------------------------------- */

#ifndef LDEM_LSQ_H
#define LDEM_LSQ_H

#include "ldem_rbsn.h"

namespace LDEM {
namespace lsq {

/* Per grain, the least-squares estimate G = S M^-1: S = sum w u (x) d0 changes every
   step, M = sum w d0 (x) d0 (body frame) only when the grain's set of intact bonds
   does (a rupture, a split).  Pass 1, every step: S (9) and the number of broken bonds
   (its key: a grain whose count changed needs a new M^-1); pass 2, only for such grains:
   M (9). */
static constexpr int ACC_S = 0, ACC_BROKEN = 9, NACC1 = 10, ACC_M = 10, NACC = 19;

// one bond end: S += w u (x) d0
LDEM_HOT void tally_s(double *s, double w, const double *u, const double *d0)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) s[3 * p + q] += w * u[p] * d0[q];
}

// one bond end: M += w d0 (x) d0
inline void tally_m(double *m, double w, const double *d0)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) m[3 * p + q] += w * d0[p] * d0[q];
}

/* The change of a bond's nucleus-to-nucleus vector seen from each end: uA =
   R_A^T D - h n (A's frame), uB = -R_B^T D + h n_B (B's frame), with D the
   current vector from A's nucleus to B's; the reference vectors are h n and
   -h n_B. */
LDEM_HOT void nucleus_jumps(const double *rec, const double *xa, const double *xb,
                          const double *Ra, const double *Rb, double *uA, double *uB)
{
  double NA[3], NB[3], D[3];
  rbsn::matvec(Ra, rec + REC_PA, NA);
  rbsn::matvec(Rb, rec + REC_PB, NB);
  for (int k = 0; k < 3; k++) D[k] = (xb[k] + NB[k]) - (xa[k] + NA[k]);
  const double h = rec[REC_H];
  for (int k = 0; k < 3; k++) {
    uA[k] = Ra[k] * D[0] + Ra[3 + k] * D[1] + Ra[6 + k] * D[2] - h * rec[REC_N + k];
    uB[k] = -(Rb[k] * D[0] + Rb[3 + k] * D[1] + Rb[6 + k] * D[2]) + h * rec[REC_NB + k];
  }
}

// both ends of an intact bond (a: the smaller ID): S of each end that this rank keeps
// (s_a, s_b: the end is owned here or newton bond is on; else nullptr)
LDEM_HOT void tally_bond(const double *rec, const double *xa, const double *xb, const double *Ra,
                       const double *Rb, double *s_a, double *s_b)
{
  const double w = rec[REC_KA], h = rec[REC_H];    // w = A/h
  double uA[3], uB[3], d0[3];
  nucleus_jumps(rec, xa, xb, Ra, Rb, uA, uB);
  if (s_a) {
    for (int k = 0; k < 3; k++) d0[k] = h * rec[REC_N + k];
    tally_s(s_a, w, uA, d0);
  }
  if (s_b) {
    for (int k = 0; k < 3; k++) d0[k] = -h * rec[REC_NB + k];
    tally_s(s_b, w, uB, d0);
  }
}

// both ends of an intact bond: M of each end this rank keeps (from the record alone)
inline void tally_bond_m(const double *rec, double *m_a, double *m_b)
{
  const double w = rec[REC_KA], h = rec[REC_H];
  double d0[3];
  if (m_a) {
    for (int k = 0; k < 3; k++) d0[k] = h * rec[REC_N + k];
    tally_m(m_a, w, d0);
  }
  if (m_b) {
    for (int k = 0; k < 3; k++) d0[k] = -h * rec[REC_NB + k];
    tally_m(m_b, w, d0);
  }
}

/* The symmetric form (force symmetric): per grain the sums V eps = sym(sum u (x) g) over
   its bonds with shared-facet weights g (the records' REC_GA / REC_GB, ldem_estimator.h),
   the counts of its broken bonds and of its bonds without weights or with a partner
   outside the group (either switches the grain to the least-squares estimate), then
   the least-squares sums of such grains (S at ACC_S, M at ACC_S + 9, made only where
   needed). */
namespace sym {
  static constexpr int ACC_SG = 0, ACC_BROKEN = 9, ACC_BAD = 10, NACC1 = 11, ACC_S = 11,
                       NACC = 29;

  // an intact bond of two grains of the group (a: the smaller ID): u (x) g for each end
  // this rank keeps (acc_a, acc_b non-null), or a count where that end has no weights
  LDEM_HOT void tally_bond(const double *rec, const double *xa, const double *xb,
                         const double *Ra, const double *Rb, double *acc_a, double *acc_b)
  {
    double uA[3], uB[3];
    nucleus_jumps(rec, xa, xb, Ra, Rb, uA, uB);
    if (acc_a) {
      if (rec[REC_GOKA] == 1.0) {
        const double *g = rec + REC_GA;
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_a[ACC_SG + 3 * p + q] += uA[p] * g[q];
      } else
        acc_a[ACC_BAD] += 1.0;
    }
    if (acc_b) {
      if (rec[REC_GOKB] == 1.0) {
        const double *g = rec + REC_GB;
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_b[ACC_SG + 3 * p + q] += uB[p] * g[q];
      } else
        acc_b[ACC_BAD] += 1.0;
    }
  }

  // one bond of the first pass (a: the smaller ID; acc_a, acc_b: the ends this rank keeps,
  // else null): a partner outside the group makes the other end's weights inapplicable, a
  // broken bond is counted, an intact bond of two grains of the group is summed
  inline void tally(const double *rec, bool in_a, bool in_b, bool broken, const double *xa,
                    const double *xb, const double *Ra, const double *Rb, double *acc_a,
                    double *acc_b)
  {
    if (!(in_a && in_b)) {
      if (in_a && acc_a) acc_a[ACC_BAD] += 1.0;
      if (in_b && acc_b) acc_b[ACC_BAD] += 1.0;
    } else if (broken) {
      if (acc_a) acc_a[ACC_BROKEN] += 1.0;
      if (acc_b) acc_b[ACC_BROKEN] += 1.0;
    } else
      tally_bond(rec, xa, xb, Ra, Rb, acc_a, acc_b);
  }
}    // namespace sym

// the point and normal of the facet force (force average): the midpoint of the two
// grains' images of the facet centroid, and A's facet normal (lab frame).  The bond loop
// keeps them per bond for the force pass as the point (FACET_P), the area vector A n / 2
// oriented from the bond list's first grain (FACET_HN), and FACET_SIGN: +1 where that grain
// is A (the smaller ID), -1 where it is B, 0 where the fix does not act on the bond
static constexpr int FACET_P = 0, FACET_HN = 3, FACET_SIGN = 6, NFACET = 7;
inline void facet_point_normal(const double *rec, const double *xa, const double *xb,
                               const double *Ra, const double *Rb, double *pm, double *nl)
{
  double armA[3], armB[3];
  rbsn::matvec(Ra, rec + REC_ARMA, armA);
  rbsn::matvec(Rb, rec + REC_ARMB, armB);
  for (int k = 0; k < 3; k++) pm[k] = 0.5 * (xa[k] + armA[k] + xb[k] + armB[k]);
  rbsn::matvec(Ra, rec + REC_N, nl);
}

}    // namespace lsq
}    // namespace LDEM

#endif
