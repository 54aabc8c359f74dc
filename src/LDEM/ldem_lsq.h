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

/* Per grain, the least-squares estimate G = S M^-1 (body frame) with
     S = sum w u (x) d0,  M = sum w d0 (x) d0,  w = A/h,
   u the change of the bond's nucleus-to-nucleus vector seen from the grain and d0 = h m
   its reference (m: the facet normal in the grain's frame, from the grain to its
   partner; u = R^T D - h m with D the current vector between the nuclei, lab frame).
   The bond loop sums the same in the lab frame,
     T = R S = sum (D - h R m) (x) (A m),
   one outer product per end and no rotation back into the body frame (R m of A's end is
   the facet normal that the spring kernel has made already); the grain applies R^T once
   (lab_gradient).  The vectors summed are the small changes D - h R m, not D itself, so
   that the sum keeps the digits of the strain whatever its order (1 or more ranks).
   M changes only when the grain's set of intact bonds does (a rupture, a split).
   Pass 1, every step: T (9) and the number of broken bonds (its key: a grain whose count
   changed needs a new M^-1), rows of NACC; pass 2, only for such grains: M (9) and C (9,
   below), rows of NACCM of their own.

   Grain nuclei.  D is (x_B + R_B p_B) - (x_A + R_A p_A) with the nucleus offsets p of
   the bond's record (body frames): two rotations per bond.  Every record of a grain
   holds the same nucleus up to round-off (each bond's two ends were made by one of the
   two grains, from its own face), so the bond style can make each grain's nucleus in
   the lab frame once per step, X = x + R p (p: one record's offset, chosen alike on every
   rank by the fix), and D = X_B - X_A needs no rotation.  What that changes, the offsets
   delta = p - p_rec of each end (1e-11 h on a 10^4-grain box), is added back per grain:
   with R_A^T R_B = R(q0) (the record's reference relative rotation)
     T_A += R_A C_A,  C_A = sum (delta_A - R(q0) delta_B) (x) (A m_A),
     T_B += R_B C_B,  C_B = sum (R(q0)^T delta_A - delta_B) (x) (A m_B),
   exact while the relative rotation is the reference one, else off by the relative
   rotation times |delta| (1e-11 h times the strain). */
static constexpr int ACC_S = 0, ACC_BROKEN = 9, NACC = 10;
/* M and C, summed only when a grain's cached M^-1 is out of date, live in rows of their
   own (the bond loop then writes 80 bytes per grain, not 224: at 1e5 grains and more the
   rows it updates stay in the caches) */
static constexpr int ACCM_M = 0, ACCM_C = 9, NACCM = 18;

// one bond end: T += u (x) (A m)
LDEM_HOT void tally_t(double *t, const double *u, double area, const double *m)
{
  const double g[3] = {area * m[0], area * m[1], area * m[2]};
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) t[3 * p + q] += u[p] * g[q];
}

// one bond end: M += w d0 (x) d0
inline void tally_m(double *m, double w, const double *d0)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) m[3 * p + q] += w * d0[p] * d0[q];
}

// the current vector from A's nucleus to B's (lab frame)
LDEM_HOT void nucleus_vector(const double *rec, const double *xa, const double *xb,
                             const double *Ra, const double *Rb, double *D)
{
  double NA[3], NB[3];
  rbsn::matvec(Ra, rec + REC_PA, NA);
  rbsn::matvec(Rb, rec + REC_PB, NB);
  for (int k = 0; k < 3; k++) D[k] = (xb[k] + NB[k]) - (xa[k] + NA[k]);
}

/* The change of a bond's nucleus-to-nucleus vector seen from each end: uA =
   R_A^T D - h n (A's frame), uB = -R_B^T D + h n_B (B's frame); the reference
   vectors are h n and -h n_B. */
LDEM_HOT void nucleus_jumps(const double *rec, const double *xa, const double *xb,
                          const double *Ra, const double *Rb, double *uA, double *uB)
{
  double D[3];
  nucleus_vector(rec, xa, xb, Ra, Rb, D);
  const double h = rec[REC_H];
  for (int k = 0; k < 3; k++) {
    uA[k] = Ra[k] * D[0] + Ra[3 + k] * D[1] + Ra[6 + k] * D[2] - h * rec[REC_N + k];
    uB[k] = -(Rb[k] * D[0] + Rb[3 + k] * D[1] + Rb[6 + k] * D[2]) + h * rec[REC_NB + k];
  }
}

/* both ends of an intact bond from its nucleus vector D (lab frame) and R_A n (nla):
   T of each end that this rank keeps (t_a, t_b: the end is owned here or newton bond is
   on; else nullptr).  B's reference vector is -h n_B and its u is -(R_B^T D - h n_B): the
   two signs cancel. */
LDEM_HOT void tally_ends_of(double h, double area, const double *n, const double *nb,
                            const double *D, const double *Rb, const double *nla, double *t_a,
                            double *t_b)
{
  double m[3], u[3];
  if (t_a) {
    for (int k = 0; k < 3; k++) u[k] = D[k] - h * nla[k];
    tally_t(t_a, u, area, n);
  }
  if (t_b) {
    rbsn::matvec(Rb, nb, m);
    for (int k = 0; k < 3; k++) u[k] = D[k] - h * m[k];
    tally_t(t_b, u, area, nb);
  }
}
LDEM_HOT void tally_ends(const double *rec, const double *D, const double *Rb,
                         const double *nla, double *t_a, double *t_b)
{
  const double h = rec[REC_H], area = rec[REC_KA] * h;    // w h = A (the record's share)
  tally_ends_of(h, area, rec + REC_N, rec + REC_NB, D, Rb, nla, t_a, t_b);
}

/* The values of a record that the sums from the grains' nuclei read (h, the record's
   area share w h, A's and B's normals in their body frames), as a row of its own: 64
   bytes per bond, one cache line, where the pass that makes only the sums would read
   three lines of the bond loop's copy of the record (BondRBSNAniso::tally_only). */
static constexpr int TAL_H = 0, TAL_AREA = 1, TAL_N = 2, TAL_NB = 5, NTAL = 8;
inline void tally_row(const double *rec, double *t)
{
  t[TAL_H] = rec[REC_H];
  t[TAL_AREA] = rec[REC_KA] * rec[REC_H];
  for (int k = 0; k < 3; k++) {
    t[TAL_N + k] = rec[REC_N + k];
    t[TAL_NB + k] = rec[REC_NB + k];
  }
}
// tally_bond_nuclei from such a row (the same arithmetic: bit-identical sums); A's lab
// normal R_A n made here
LDEM_HOT void tally_row_nuclei(const double *t, const double *XA, const double *XB,
                               const double *Ra, const double *Rb, double *t_a, double *t_b)
{
  const double D[3] = {XB[0] - XA[0], XB[1] - XA[1], XB[2] - XA[2]};
  double nla[3];
  if (t_a) rbsn::matvec(Ra, t + TAL_N, nla);
  tally_ends_of(t[TAL_H], t[TAL_AREA], t + TAL_N, t + TAL_NB, D, Rb, nla, t_a, t_b);
}

/* both ends of an intact bond (a: the smaller ID), D from the record's nucleus offsets;
   nla: R_A n if the caller has it (the spring kernel's facet normal), else nullptr */
LDEM_HOT void tally_bond(const double *rec, const double *xa, const double *xb, const double *Ra,
                       const double *Rb, const double *nla, double *t_a, double *t_b)
{
  double D[3], m[3];
  nucleus_vector(rec, xa, xb, Ra, Rb, D);
  if (t_a && !nla) {
    rbsn::matvec(Ra, rec + REC_N, m);
    nla = m;
  }
  tally_ends(rec, D, Rb, nla, t_a, t_b);
}

/* the same from the grains' lab-frame nuclei XA, XB: no rotation of the record's
   nucleus offsets; nla: R_A n (the spring kernel's facet normal) */
LDEM_HOT void tally_bond_nuclei(const double *rec, const double *XA, const double *XB,
                                const double *Rb, const double *nla, double *t_a, double *t_b)
{
  const double D[3] = {XB[0] - XA[0], XB[1] - XA[1], XB[2] - XA[2]};
  tally_ends(rec, D, Rb, nla, t_a, t_b);
}

/* both ends of an intact bond: the corrections C (body frames) of tally_bond_nuclei for
   the grains' nucleus offsets pa, pb (body frames) */
inline void tally_bond_c(const double *rec, const double *pa, const double *pb, double *c_a,
                         double *c_b)
{
  double Q[9], da[3], db[3], v[3];
  rbsn::quat_to_mat(rec + REC_Q0, Q);    // R_A^T R_B of the reference state
  for (int k = 0; k < 3; k++) {
    da[k] = pa[k] - rec[REC_PA + k];
    db[k] = pb[k] - rec[REC_PB + k];
  }
  const double area = rec[REC_KA] * rec[REC_H];
  if (c_a) {
    rbsn::matvec(Q, db, v);
    for (int k = 0; k < 3; k++) v[k] = da[k] - v[k];
    tally_t(c_a, v, area, rec + REC_N);
  }
  if (c_b) {
    for (int k = 0; k < 3; k++) v[k] = Q[k] * da[0] + Q[3 + k] * da[1] + Q[6 + k] * da[2] - db[k];
    tally_t(c_b, v, area, rec + REC_NB);
  }
}

// G = S M^-1 (any frame of S's first index)
inline void times_minv(const double *S, const double *Mi, double *G)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      G[3 * p + q] = S[3 * p] * Mi[q] + S[3 * p + 1] * Mi[3 + q] + S[3 * p + 2] * Mi[6 + q];
}

// e = sym(G)
inline void sym_part(const double *G, double *e)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) e[3 * p + q] = 0.5 * (G[3 * p + q] + G[3 * q + p]);
}

// the gradient of a grain's estimate in the lab frame, R G R^T = T M^-1 R^T, from its
// sums T = R S and its cached M^-1
inline void lab_gradient(const double *T, const double *Mi, const double *R, double *Gl)
{
  double W[9];
  times_minv(T, Mi, W);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      Gl[3 * p + q] = W[3 * p] * R[3 * q] + W[3 * p + 1] * R[3 * q + 1] + W[3 * p + 2] * R[3 * q + 2];
}

// S = R^T T (body frame)
inline void body_sums(const double *T, const double *R, double *S)
{
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      S[3 * p + q] = R[p] * T[q] + R[3 + p] * T[3 + q] + R[6 + p] * T[6 + q];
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
   the least-squares sums of such grains (T at ACC_S, M at ACC_S + 9, made only where
   needed). */
namespace sym {
  static constexpr int ACC_SG = 0, ACC_BROKEN = 9, ACC_BAD = 10, NACC1 = 11, ACC_S = 11,
                       NACC = 29;

  /* The sums in the lab frame, R S R^T = sum (R u) (x) (R g), as the bond loop makes them
     (lab_tally), with u the change of the nucleus-to-nucleus vector seen from each end's
     body frame (nucleus_jumps) and g the end's weights: R u = D - h R n for A's end and
     -(D - h R_B n_B) for B's, R g the rotated weights.  The bond loop leaves per bond what the force pass needs (BOND_*,
     lab frame): the two nuclei, the two rotated weight vectors, A's facet normal, and
     BOND_SIGN (+1: the bond list's first grain is A, -1: it is B, 0: the fix does not act
     on the bond), so that the force pass reads neither the records, nor the rotations,
     nor the IDs. */
  static constexpr int BOND_NA = 0, BOND_NB = 3, BOND_GA = 6, BOND_GB = 9, BOND_N = 12,
                       BOND_SIGN = 15, NBOND = 16;

  // an intact bond of two grains of the group (a: the smaller ID; nla: R_A n, the spring
  // kernel's facet normal); out: the bond's row of the force pass's data (BOND_SIGN is the
  // caller's)
  LDEM_HOT void lab_bond(const double *rec, const double *nla, const double *xa,
                         const double *xb, const double *Ra, const double *Rb, double *acc_a,
                         double *acc_b, double *out)
  {
    double *NA = out + BOND_NA, *NB = out + BOND_NB, *gA = out + BOND_GA, *gB = out + BOND_GB;
    rbsn::matvec(Ra, rec + REC_PA, NA);
    rbsn::matvec(Rb, rec + REC_PB, NB);
    double D[3];
    for (int k = 0; k < 3; k++) {
      NA[k] += xa[k];
      NB[k] += xb[k];
      D[k] = NB[k] - NA[k];
      out[BOND_N + k] = nla[k];
    }
    rbsn::matvec(Ra, rec + REC_GA, gA);
    rbsn::matvec(Rb, rec + REC_GB, gB);
    const double h = rec[REC_H];
    if (acc_a) {
      if (rec[REC_GOKA] == 1.0) {
        const double u[3] = {D[0] - h * nla[0], D[1] - h * nla[1], D[2] - h * nla[2]};
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_a[ACC_SG + 3 * p + q] += u[p] * gA[q];
      } else
        acc_a[ACC_BAD] += 1.0;
    }
    if (acc_b) {
      if (rec[REC_GOKB] == 1.0) {
        double nb[3];
        rbsn::matvec(Rb, rec + REC_NB, nb);
        const double u[3] = {h * nb[0] - D[0], h * nb[1] - D[1], h * nb[2] - D[2]};
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_b[ACC_SG + 3 * p + q] += u[p] * gB[q];
      } else
        acc_b[ACC_BAD] += 1.0;
    }
  }

  // one bond of the first pass in the lab frame (as tally; out: the bond's row, its sign
  // 0 where the fix does not act on it)
  inline void lab_tally(const double *rec, const double *nla, bool in_a, bool in_b, bool broken,
                        const double *xa, const double *xb, const double *Ra, const double *Rb,
                        double *acc_a, double *acc_b, double sign, double *out)
  {
    if (!(in_a && in_b)) {
      if (in_a && acc_a) acc_a[ACC_BAD] += 1.0;
      if (in_b && acc_b) acc_b[ACC_BAD] += 1.0;
      out[BOND_SIGN] = 0.0;
    } else if (broken) {
      if (acc_a) acc_a[ACC_BROKEN] += 1.0;
      if (acc_b) acc_b[ACC_BROKEN] += 1.0;
      out[BOND_SIGN] = 0.0;
    } else {
      lab_bond(rec, nla, xa, xb, Ra, Rb, acc_a, acc_b, out);
      out[BOND_SIGN] = sign;
    }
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
