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

#include "ldem_fracture.h"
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

  /* The first pass's sums in the mixed frame of the least-squares forms (above),
       T = sum u (x) g,  SG = R S R^T = T R^T,
     with u the change of the nucleus-to-nucleus vector seen from each end, lab frame, and g
     the end's weights in its body frame: the weights need no rotation, and the grain
     applies R^T once (lab_sums).  The force pass likewise multiplies the body weights by
     T' = T_lab R, made once per grain.  Both passes read per bond only a row made by the
     fix from the record (make_row, NSROW values) after each neighbour build and after the
     weights change (two cache lines: weights, reference vectors, which ends have weights,
     the facet's state and the bond's orientation; a grain with the least-squares estimate
     and the rupture check read the normals and the area from the record; with slivers
     yes 22 values, the ends' least-squares vectors too, so that the grains with slivers
     sum their least-squares T in the same pass, set_row_lsq), and the grains' nuclei in
     the lab frame, X = x + R p, once per grain.

     The nuclei.  With D = X_B - X_A from the grains' nuclei (p: one record's offset, the
     same on every rank; "Grain nuclei" above), each end's reference vector absorbs the
     offsets delta = p - p_rec of the record's ends: with Q = R(q0) = R_A^T R_B of the
     reference state,
       u_A = D - R_A m_A,  m_A = h n_A - delta_A + Q delta_B,
       u_B = R_B m_B - D,  m_B = h n_B + delta_B - Q^T delta_A,
     which is D_rec - h R_A n_A (and h R_B n_B - D_rec) for every rigid motion, so no
     stress at rest, and off by the relative rotation since the reference times delta
     otherwise (delta: 1e-11 h on a 10^4-grain box).  The energy is then a function of the
     nuclei and rotations whose exact gradient the force pass applies (each u depends on
     D and on its own end's rotation only).  Where the records do not agree on a nucleus,
     delta = 0 and the nuclei are the records' (record_nuclei, two rotations per bond). */
  static constexpr int SR_GA = 0, SR_GB = 3, SR_MA = 6, SR_MB = 9, SR_OK = 12, SR_STATE = 13,
                       SR_SIGN = 14, SR_LS = 15, NSROW = 16;
  // slivers yes: rows of NSROW_LS values, with the ends' least-squares vectors (SR_WA: A n_A;
  // SR_WB: -A n_B, for B's u of the first pass) and in SR_LS which ends sum them in the
  // first pass too (1: A, 2: B; set_row_lsq), so that the grains with slivers need no pass
  // of their own
  static constexpr int SR_WA = 16, SR_WB = 19, NSROW_LS = 22;

  // a bond's row from its record (dA, dB: the offsets delta of its ends, or nullptr for
  // none; sign: +1 where the bond list's first grain is the record's A, else -1)
  inline void make_row(const double *rec, const double *dA, const double *dB, double sign,
                       double *r)
  {
    const double h = rec[REC_H];
    for (int k = 0; k < 3; k++) {
      r[SR_GA + k] = rec[REC_GA + k];
      r[SR_GB + k] = rec[REC_GB + k];
      r[SR_MA + k] = h * rec[REC_N + k];
      r[SR_MB + k] = h * rec[REC_NB + k];
    }
    if (dA && dB) {
      double Q[9], v[3];
      rbsn::quat_to_mat(rec + REC_Q0, Q);
      rbsn::matvec(Q, dB, v);
      for (int k = 0; k < 3; k++) {
        r[SR_MA + k] += v[k] - dA[k];
        r[SR_MB + k] += dB[k] - (Q[k] * dA[0] + Q[3 + k] * dA[1] + Q[6 + k] * dA[2]);
      }
    }
    r[SR_OK] = (rec[REC_GOKA] == 1.0 ? 1.0 : 0.0) + (rec[REC_GOKB] == 1.0 ? 2.0 : 0.0);
    r[SR_STATE] = rec[REC_STATE];
    r[SR_SIGN] = sign;
    r[SR_LS] = 0.0;
  }

  // slivers yes: which ends of a row (made by make_row, NSROW_LS values) also sum their
  // least-squares T in the first pass (flags: 1 A, 2 B), and their vectors, the record's
  // share w h of the facet area times the ends' normals (B's negated: the first pass's u of
  // B is R_B m_B - D, the least-squares sums' D - R_B m_B)
  inline void set_row_lsq(const double *rec, int flags, double *r)
  {
    const double area = rec[REC_KA] * rec[REC_H];
    r[SR_LS] = flags;
    for (int k = 0; k < 3; k++) {
      r[SR_WA + k] = area * rec[REC_N + k];
      r[SR_WB + k] = -(area * rec[REC_NB + k]);
    }
  }

  // a bond's two nuclei from its record, x + R p (lab frame)
  inline void record_nuclei(const double *rec, const double *xa, const double *xb,
                            const double *Ra, const double *Rb, double *NA, double *NB)
  {
    rbsn::matvec(Ra, rec + REC_PA, NA);
    rbsn::matvec(Rb, rec + REC_PB, NB);
    for (int k = 0; k < 3; k++) {
      NA[k] += xa[k];
      NB[k] += xb[k];
    }
  }

  // a bond's two nuclei: the grains' (XN: rows of stride ns that hold them from their
  // first value; nullptr: none), or its record's (into na and nb)
  LDEM_HOT void bond_nuclei(const double *XN, long ns, int a, int b, const double *rec,
                            const double *xa, const double *xb, const double *Ra,
                            const double *Rb, double *na, double *nb, const double *&NA,
                            const double *&NB)
  {
    if (XN) {
      NA = XN + ns * a;
      NB = XN + ns * b;
    } else {
      record_nuclei(rec, xa, xb, Ra, Rb, na, nb);
      NA = na;
      NB = nb;
    }
  }

  // both ends of a bond of two grains of the group, whatever its state (row r, nuclei NA,
  // NB): each end's T += u (x) g, or its count of ends without weights (ACC_BAD); with LS,
  // the ends flagged in the row's SR_LS also their least-squares T (at ACC_S) from the same
  // u, the same terms in the same order as tally_lsq
  template <int LS = 0>
  LDEM_HOT void tally_ends(const double *__restrict r, const double *__restrict NA,
                           const double *__restrict NB, const double *__restrict Ra,
                           const double *__restrict Rb, double *__restrict acc_a,
                           double *__restrict acc_b)
  {
    const double D[3] = {NB[0] - NA[0], NB[1] - NA[1], NB[2] - NA[2]};
    const int ok = (int) r[SR_OK];
    const int ls = LS ? (int) r[SR_LS] : 0;
    if (acc_a) {
      if (ok & 1) {
        double m[3];
        rbsn::matvec(Ra, r + SR_MA, m);
        const double u[3] = {D[0] - m[0], D[1] - m[1], D[2] - m[2]};
        const double *g = r + SR_GA;
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_a[ACC_SG + 3 * p + q] += u[p] * g[q];
        if (LS && (ls & 1)) {
          const double *w = r + SR_WA;
          for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) acc_a[ACC_S + 3 * p + q] += u[p] * w[q];
        }
      } else
        acc_a[ACC_BAD] += 1.0;
    }
    if (acc_b) {
      if (ok & 2) {
        double m[3];
        rbsn::matvec(Rb, r + SR_MB, m);
        const double u[3] = {m[0] - D[0], m[1] - D[1], m[2] - D[2]};
        const double *g = r + SR_GB;
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) acc_b[ACC_SG + 3 * p + q] += u[p] * g[q];
        if (LS && (ls & 2)) {
          const double *w = r + SR_WB;
          for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++) acc_b[ACC_S + 3 * p + q] += u[p] * w[q];
        }
      } else
        acc_b[ACC_BAD] += 1.0;
    }
  }

  // the least-squares sums (the LDEM::lsq layout) of a bond's ends from the same vectors:
  // T_A += (D - R_A m_A) (x) (A n_A), T_B += (D - R_B m_B) (x) (A n_B) (B's two signs
  // cancel, as in lsq::tally_ends_of; A the record's share w h, n the record's normals)
  LDEM_HOT void tally_lsq(const double *r, const double *rec, const double *NA,
                          const double *NB, const double *Ra, const double *Rb, double *t_a,
                          double *t_b)
  {
    const double D[3] = {NB[0] - NA[0], NB[1] - NA[1], NB[2] - NA[2]};
    const double area = rec[REC_KA] * rec[REC_H];
    double m[3], u[3];
    if (t_a) {
      rbsn::matvec(Ra, r + SR_MA, m);
      for (int k = 0; k < 3; k++) u[k] = D[k] - m[k];
      tally_t(t_a, u, area, rec + REC_N);
    }
    if (t_b) {
      rbsn::matvec(Rb, r + SR_MB, m);
      for (int k = 0; k < 3; k++) u[k] = D[k] - m[k];
      tally_t(t_b, u, area, rec + REC_NB);
    }
  }

  // one bond of the first pass (in_a, in_b: its grains are in the fix's group)
  LDEM_HOT void tally(const double *r, bool in_a, bool in_b, const double *NA,
                      const double *NB, const double *Ra, const double *Rb, double *acc_a,
                      double *acc_b)
  {
    if (!(in_a && in_b)) {
      if (in_a && acc_a) acc_a[ACC_BAD] += 1.0;
      if (in_b && acc_b) acc_b[ACC_BAD] += 1.0;
    } else if (r[SR_STATE] != BOND_INTACT) {
      // broken facets leave the sums; counted (a grain whose count changed is re-solved)
      if (acc_a) acc_a[ACC_BROKEN] += 1.0;
      if (acc_b) acc_b[ACC_BROKEN] += 1.0;
    } else
      tally_ends<1>(r, NA, NB, Ra, Rb, acc_a, acc_b);
  }

  /* The force pass.  Per grain (fix fictitious-stress's ts, local grains and ghosts): T'
     (9, row-major: the lab force of a body-frame weight vector), the estimator (EST_*; a
     grain outside the fix's group EST_OUT), and the position and lab-frame nucleus; the
     first NTS_FWD values are forwarded, the rest made on each rank.  A bond's two force
     pairs: F1 = T'_A g_A from A's energy acts on A at B's nucleus (and -F1 on B there), F2
     = T'_B g_B from B's energy on B at A's nucleus (and -F2 on A); g is an end's
     body-frame weights, or for least squares its vector A n (the record's normal and
     area); a grain with the sliver term (EST_SURF) has both, the second with its own T'
     (Tc). */
  static constexpr int TS_MODE = 9, NTS_FWD = 10, TS_X = 10, TS_NUC = 13, NTS = 16;
  enum { EST_OUT = -1, EST_NONE = 0, EST_SHARED = 1, EST_LSQ = 2, EST_SURF = 3 };

  LDEM_HOT void force_pair(const double *r, const double *rec, const double *Ta,
                           const double *Tb, const double *Tca, const double *Tcb, double *F1,
                           double *F2)
  {
    // one end: F = T' v with v its shared weights g, or its least-squares vector w = s A n
    // (the record's area and the end's normal, read only then); with the sliver term
    // (EST_SURF) both, Tc' on w
    auto end = [rec](const double *T, const double *Tc, const double *g, int normal, double s,
                     double *F) {
      const int mode = (int) T[TS_MODE];
      double w[3];
      const double *v = g;
      if (mode == EST_LSQ || mode == EST_SURF) {
        const double area = s * rec[REC_AREA];
        for (int k = 0; k < 3; k++) w[k] = area * rec[normal + k];
        if (mode == EST_LSQ) v = w;
      }
      for (int k = 0; k < 3; k++) F[k] = T[3 * k] * v[0] + T[3 * k + 1] * v[1] + T[3 * k + 2] * v[2];
      if (mode == EST_SURF)
        for (int k = 0; k < 3; k++)
          F[k] += Tc[3 * k] * w[0] + Tc[3 * k + 1] * w[1] + Tc[3 * k + 2] * w[2];
    };
    end(Ta, Tca, r + SR_GA, REC_N, 1.0, F1);
    end(Tb, Tcb, r + SR_GB, REC_NB, -1.0, F2);
  }

  // the pair's loads: F on A (-F on B) and the torques on A and B, from the positions x
  // and nuclei N of the two grains
  LDEM_HOT void pair_loads(const double *F1, const double *F2, const double *xa,
                           const double *xb, const double *NA, const double *NB, double *F,
                           double *tA, double *tB)
  {
    // A: (N_B - x_A) x F1 - (N_A - x_A) x F2; B: (N_A - x_B) x F2 - (N_B - x_B) x F1, which
    // is -tA - (x_A - x_B) x F (the pair has no moment)
    const double lab[3] = {NB[0] - xa[0], NB[1] - xa[1], NB[2] - xa[2]};
    const double laa[3] = {NA[0] - xa[0], NA[1] - xa[1], NA[2] - xa[2]};
    const double dab[3] = {xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]};
    double c1[3], c2[3], c3[3];
    for (int k = 0; k < 3; k++) F[k] = F1[k] - F2[k];
    rbsn::cross(lab, F1, c1);
    rbsn::cross(laa, F2, c2);
    rbsn::cross(dab, F, c3);
    for (int k = 0; k < 3; k++) {
      tA[k] = c1[k] - c2[k];
      tB[k] = -tA[k] - c3[k];
    }
  }

  // the facet's share of the fictitious stress, A (sigma_A + sigma_B)/2 . n (Voigt lab
  // stresses, nl A's lab normal): what the rupture criteria add to the spring force
  LDEM_HOT void facet_share(const double *Sa, const double *Sb, double area, const double *nl,
                            double *Fc)
  {
    const double h = 0.5 * area;
    Fc[0] = h * ((Sa[0] + Sb[0]) * nl[0] + (Sa[3] + Sb[3]) * nl[1] + (Sa[4] + Sb[4]) * nl[2]);
    Fc[1] = h * ((Sa[3] + Sb[3]) * nl[0] + (Sa[1] + Sb[1]) * nl[1] + (Sa[5] + Sb[5]) * nl[2]);
    Fc[2] = h * ((Sa[4] + Sb[4]) * nl[0] + (Sa[5] + Sb[5]) * nl[1] + (Sa[2] + Sb[2]) * nl[2]);
  }

  // a grain's lab-frame sums SG = T R^T
  inline void lab_sums(const double *T, const double *R, double *SG)
  {
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++)
        SG[3 * p + q] = T[3 * p] * R[3 * q] + T[3 * p + 1] * R[3 * q + 1] + T[3 * p + 2] * R[3 * q + 2];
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
