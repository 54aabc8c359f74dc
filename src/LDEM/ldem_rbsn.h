/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   RBSN facet-bond kernel (Bolander & Saito type): three linear and three
   rotational springs at the facet centroid, joined to both grain centres by
   rigid arms.  Header-only and free of LAMMPS so that the bond style's loop
   inlines it and the unit tests call it directly.

   Bond record (one per bond, in the frame of its grains; A is the grain with
   the smaller atom ID, B the other one):
     kA  = A/h         axial factor          (k_n = E A/h, k_s = alpha E A/h)
     kJ  = J/h         torsion factor        (k_tor = alpha E J/h)
     kss, ktt, kst     = Jss/h, Jtt/h, Jst/h (bending: (E/h)[[Jtt,-Jst],[-Jst,Jss]])
     n, s              facet normal (A -> B) and in-plane axis, A's body frame
     armA, armB        facet centroid relative to each centre, own body frame
     q0                relative orientation q_A^* q_B at the reference state
     area, h           facet area (strength criteria), nucleus distance
     pA, pB            Voronoi nuclei relative to each centre, own body frame
     nB                the facet normal (A -> B) in B's body frame
                       (pA, pB, nB: for the fictitious-stress strain estimator)
     state             intact (0) or broken in tension (1) or shear (2)
     gap, slip         history of the frictional contact of a broken facet
                       (see ldem_fracture.h)
     kw                share of the contact stiffness kc, kt (1; for the parts of a
                       facet cut by a grain split: their area fractions)
     1/A, 1/A^1.5      for the fracture criteria
   Kinematics are exact for large rigid rotations: the arms and the facet
   frame turn with the grains, and the relative rotation is measured from the
   reference relative orientation.
------------------------------------------------------------------------- */

#ifndef LDEM_RBSN_H
#define LDEM_RBSN_H

#include <cmath>

// the bond loop's kernels: inlined into it whatever the compiler's size heuristics say (a
// call per bond costs the loop its shared loads of the record and the rotations)
#if defined(__GNUC__)
#define LDEM_HOT inline __attribute__((always_inline))
#else
#define LDEM_HOT inline
#endif

namespace LDEM {

enum RecordIndex {
  // read by the spring loop every step: kept together at the front
  REC_KA = 0,
  REC_KJ = 1,
  REC_KSS = 2,
  REC_KTT = 3,
  REC_KST = 4,
  REC_N = 5,
  REC_S = 8,
  REC_ARMA = 11,
  REC_ARMB = 14,
  REC_Q0 = 17,
  REC_STATE = 21,
  REC_IA = 22,
  REC_IA15 = 23,
  // and by the sums of the fictitious stress (force average) in the same loop
  REC_AREA = 24,
  REC_H = 25,
  REC_NB = 26,
  // the bond loop's part of the record: the bond style keeps a copy of it per bond-list
  // entry (BondRBSNAniso::hot), a stream of 232 bytes per bond instead of 376
  REC_HOT = 29,
  // read by the nuclei choice, the contacts, the symmetric form and the output
  REC_PA = 29,
  REC_PB = 32,
  REC_GAP = 35,
  REC_SLIP = 36,
  REC_KW = 38,    // share of the contact stiffness (1; a part of a split facet: its area share)
  // the symmetric fictitious stress: each end's estimator weight vector (its body frame)
  // and whether it is valid (1), not yet computed (-1) or not applicable (0: the end's
  // grain or this facet came from a grain split)
  REC_GA = 39,
  REC_GB = 42,
  REC_GOKA = 45,
  REC_GOKB = 46,
  REC_SIZE = 47
};

/* The order of a record's values in the Bond Records section of a data file (column c
   holds rec[rec_file_index(c)]): the order of the first layout, so that data files keep
   their format whatever the layout in memory.  Layout 1 had PA, PB, NB at columns 26, 29,
   32; every other value is in its column. */
constexpr int rec_file_index(int c)
{
  return (c >= 26 && c < 29) ? REC_PA + (c - 26)
      : (c >= 29 && c < 32)  ? REC_PB + (c - 29)
      : (c >= 32 && c < 35)  ? REC_NB + (c - 32)
                             : c;
}
// ... a permutation of 0 .. REC_SIZE - 1
constexpr bool rec_file_order_is_a_permutation()
{
  for (int i = 0; i < REC_SIZE; i++) {
    const int m = rec_file_index(i);
    if (m < 0 || m >= REC_SIZE) return false;
    for (int j = 0; j < i; j++)
      if (rec_file_index(j) == m) return false;
  }
  return true;
}
static_assert(rec_file_order_is_a_permutation(), "the Bond Records column order must be a "
              "permutation of the record");

// the record layout (restart files hold records in memory order)
static constexpr int REC_LAYOUT = 2;

namespace rbsn {

  // the rows of a contiguous 2D array (LAMMPS' per-atom arrays, memory->create) by index
  // arithmetic: row j without loading its row pointer first (the hot loops' scattered
  // accesses otherwise wait for that load)
  template <class T> struct Rows {
    T *base;
    int stride;
    T *operator()(int j) const { return base + (long) stride * j; }
    // both cache lines of row j (a row of at most 128 bytes): a row of 24 or 48 bytes
    // straddles two lines for a quarter or half of the rows, one of 80 or 96 bytes always
    // spans two, and a prefetch of its first byte alone leaves the other line to a miss
    // once the rows no longer stay in the caches (10^5 grains and more)
    // (at 10^4 grains, where the rows stay in the caches, the second prefetch costs its
    // instruction: +1.8 % per step with the fictitious stress, against -4.8 % at 10^5)
    template <int RW = 0> void prefetch(int j) const
    {
      const char *p = (const char *) (base + (long) stride * j);
      __builtin_prefetch(p, RW);
      __builtin_prefetch(p + sizeof(T) * stride - 1, RW);
    }
  };

  inline void matvec(const double *R, const double *v, double *out)
  {
    out[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
    out[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
    out[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
  }

  // out = R A R^T (3x3 row-major): a body-frame tensor seen in the lab frame
  inline void rotate_tensor(const double *R, const double *A, double *out)
  {
    double t[9];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++)
        t[3 * p + q] = A[3 * p] * R[3 * q] + A[3 * p + 1] * R[3 * q + 1] + A[3 * p + 2] * R[3 * q + 2];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++)
        out[3 * p + q] = R[3 * p] * t[q] + R[3 * p + 1] * t[3 + q] + R[3 * p + 2] * t[6 + q];
  }

  inline void cross(const double *a, const double *b, double *c)
  {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
  }

  inline double dot(const double *a, const double *b)
  {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }

  // Love-Weber sum of one grain: S += sign sym(F (x) (p - x)), S = xx yy zz xy xz yz,
  // for a force sign*F acting on the grain at point p (x: the grain's centre)
  inline void love_weber_tally(double *S, double sign, const double *F, const double *p,
                               const double *x)
  {
    const double l[3] = {p[0] - x[0], p[1] - x[1], p[2] - x[2]};
    S[0] += sign * F[0] * l[0];
    S[1] += sign * F[1] * l[1];
    S[2] += sign * F[2] * l[2];
    S[3] += sign * 0.5 * (F[0] * l[1] + F[1] * l[0]);
    S[4] += sign * 0.5 * (F[0] * l[2] + F[2] * l[0]);
    S[5] += sign * 0.5 * (F[1] * l[2] + F[2] * l[1]);
  }

  // rotation matrix (row-major) of a unit quaternion (w, x, y, z)
  inline void quat_to_mat(const double *q, double *R)
  {
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = w * w + x * x - y * y - z * z;
    R[1] = 2.0 * (x * y - w * z);
    R[2] = 2.0 * (x * z + w * y);
    R[3] = 2.0 * (x * y + w * z);
    R[4] = w * w - x * x + y * y - z * z;
    R[5] = 2.0 * (y * z - w * x);
    R[6] = 2.0 * (x * z - w * y);
    R[7] = 2.0 * (y * z + w * x);
    R[8] = w * w - x * x - y * y + z * z;
  }

  // c = a * b (Hamilton product)
  inline void quat_mul(const double *a, const double *b, double *c)
  {
    c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  }

  // c = a^* * b
  inline void quat_conj_mul(const double *a, const double *b, double *c)
  {
    const double ac[4] = {a[0], -a[1], -a[2], -a[3]};
    quat_mul(ac, b, c);
  }

  // rotation vector (axis * angle) of a unit quaternion, angle in [0, pi]
  LDEM_HOT void quat_to_rotvec(const double *q, double *th)
  {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    if (w < 0.0) {
      w = -w;
      x = -x;
      y = -y;
      z = -z;
    }
    const double s2 = x * x + y * y + z * z;
    // f = 2 atan2(sn, w) / sn = (2 / w) atan(t) / t with t = sn / w.  Bonded grains turn
    // against each other by far less than 3.4 degrees (t < 0.03), where the series
    // 1 - t^2/3 + t^4/5 - t^6/7 + t^8/9 is exact to round-off (the next term is below
    // 6e-17) and costs a fifth of atan2 and no square root (one division: the bond loop
    // waits on it)
    double f;
    if (s2 < 9e-4 * w * w) {
      const double iw = 1.0 / w, t2 = s2 * iw * iw;
      f = 2.0 * iw *
          (1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0)))));
    } else {
      const double sn = std::sqrt(s2);
      f = 2.0 * std::atan2(sn, w) / sn;
    }
    th[0] = f * x;
    th[1] = f * y;
    th[2] = f * z;
  }

}    // namespace rbsn

/* Bond record from the facet in the lab frame at the reference state.
   n: unit normal from A to B; s: unit in-plane axis; J**: second moments
   about the centroid c in (s, t = n x s); h: nucleus distance. */
inline void rbsn_make_record(double area, const double *c, const double *n, const double *s,
                             double Jss, double Jtt, double Jst, double h, const double *xA,
                             const double *xB, const double *RA, const double *RB,
                             const double *qA, const double *qB, double *rec,
                             const double *nucA = nullptr)
{
  using namespace rbsn;
  rec[REC_KA] = area / h;
  rec[REC_KJ] = (Jss + Jtt) / h;
  rec[REC_KSS] = Jss / h;
  rec[REC_KTT] = Jtt / h;
  rec[REC_KST] = Jst / h;
  double la[3], lb[3];
  for (int k = 0; k < 3; k++) {
    la[k] = c[k] - xA[k];
    lb[k] = c[k] - xB[k];
  }
  // R^T v: R is row-major, so use its columns
  for (int k = 0; k < 3; k++) {
    rec[REC_N + k] = RA[k] * n[0] + RA[3 + k] * n[1] + RA[6 + k] * n[2];
    rec[REC_S + k] = RA[k] * s[0] + RA[3 + k] * s[1] + RA[6 + k] * s[2];
    rec[REC_ARMA + k] = RA[k] * la[0] + RA[3 + k] * la[1] + RA[6 + k] * la[2];
    rec[REC_ARMB + k] = RB[k] * lb[0] + RB[3 + k] * lb[1] + RB[6 + k] * lb[2];
  }
  quat_conj_mul(qA, qB, rec + REC_Q0);
  rec[REC_AREA] = area;
  rec[REC_H] = h;
  // nuclei: N_A given (or the centre), N_B = N_A + h n
  double pa[3], pb[3];
  for (int k = 0; k < 3; k++) {
    const double NA = nucA ? nucA[k] : xA[k];
    pa[k] = NA - xA[k];
    pb[k] = NA + h * n[k] - xB[k];
  }
  for (int k = 0; k < 3; k++) {
    rec[REC_PA + k] = RA[k] * pa[0] + RA[3 + k] * pa[1] + RA[6 + k] * pa[2];
    rec[REC_PB + k] = RB[k] * pb[0] + RB[3 + k] * pb[1] + RB[6 + k] * pb[2];
    rec[REC_NB + k] = RB[k] * n[0] + RB[3 + k] * n[1] + RB[6 + k] * n[2];
  }
  rec[REC_STATE] = rec[REC_GAP] = rec[REC_SLIP] = rec[REC_SLIP + 1] = 0.0;
  rec[REC_KW] = 1.0;
  for (int k = 0; k < 3; k++) rec[REC_GA + k] = rec[REC_GB + k] = 0.0;
  rec[REC_GOKA] = rec[REC_GOKB] = -1.0;
  rec[REC_IA] = 1.0 / area;
  rec[REC_IA15] = rec[REC_IA] / std::sqrt(area);
}

/* Kinematics of the two facet points of a bond record (shared by the spring
   kernel, the broken-facet contact and the bond style's bookkeeping):
   facet frame (n, s, t = n x s, lab), the jump d = (x_B + l_B) - (x_A + l_A) of
   the two material points, and the levers from the centres to their midpoint,
   where the forces act. */
struct FacetKinematics {
  double nl[3], sl[3], tl[3];
  double d[3];
  double pm[3];    // the midpoint of the two facet points (lab)
  double lA[3], lB[3];
};

LDEM_HOT void facet_kinematics(const double *rec, const double *xA, const double *xB,
                             const double *RA, const double *RB, FacetKinematics &fk)
{
  using namespace rbsn;
  double armA[3], armB[3];
  matvec(RA, rec + REC_ARMA, armA);
  matvec(RB, rec + REC_ARMB, armB);
  matvec(RA, rec + REC_N, fk.nl);
  matvec(RA, rec + REC_S, fk.sl);
  cross(fk.nl, fk.sl, fk.tl);
  for (int k = 0; k < 3; k++) {
    fk.d[k] = (xB[k] + armB[k]) - (xA[k] + armA[k]);
    fk.pm[k] = 0.5 * (xA[k] + armA[k] + xB[k] + armB[k]);
    fk.lA[k] = fk.pm[k] - xA[k];
    fk.lB[k] = fk.pm[k] - xB[k];
  }
}

/* Torques of a force F on A (-F on B) at the facet-point midpoint and a
   moment M on A (-M on B). */
LDEM_HOT void facet_torques(const FacetKinematics &fk, const double *F, const double *M,
                          double *TA, double *TB)
{
  double c[3];
  rbsn::cross(fk.lA, F, c);
  for (int k = 0; k < 3; k++) TA[k] = c[k] + M[k];
  rbsn::cross(fk.lB, F, c);
  for (int k = 0; k < 3; k++) TB[k] = -c[k] - M[k];
}

/* Spring state of one bond: what the fracture criteria and the output need. */
struct BondState {
  double dn, ds, dt;       // displacement jump at the facet, facet frame
  double thn, ths, tht;    // relative rotation, facet frame
  double Fn, Fs, Ft;       // spring force on A, facet frame (tension positive)
  double Mn, Ms, Mt;       // spring moment on A, facet frame
  double Tl[3];            // spring shear force on A, lab frame: Fs s + Ft t
};

/* Forces and torques of one RBSN bond (rbsn_bond below), and with TRACTION a second
   force at the same point, the facet force of fix fictitious-stress's force average:
   Ff = (A/2) (sigma_A + sigma_B) n on A (-Ff on B), from Sab = sigma_A + sigma_B (lab
   frame, Voigt order xx yy zz xy xz yz; nullptr: none).  The spring force stays in F, the
   torques TA, TB are those of both: one update of the grains for the two. */
template <bool TRACTION>
LDEM_HOT double rbsn_bond_impl(const double *rec, double E, double alpha, const double *xA,
                               const double *xB, const double *RA, const double *RB,
                               const double *qA, const double *qB, double *F, double *TA,
                               double *TB, BondState *state, double *facet, const double *Sab,
                               double *Ff)
{
  using namespace rbsn;
  FacetKinematics fk;
  facet_kinematics(rec, xA, xB, RA, RB, fk);
  if (facet)
    for (int k = 0; k < 3; k++) {
      facet[k] = fk.pm[k];
      facet[3 + k] = fk.nl[k];
    }
  const double *nl = fk.nl, *sl = fk.sl, *tl = fk.tl;

  // displacement jump of the two material points at the facet centroid; the linear
  // springs k_n n (x) n + k_s (s (x) s + t (x) t) = k_s I + (k_n - k_s) n (x) n, so the
  // force needs only the normal part of the jump (its in-plane parts: for the state)
  const double dn = dot(fk.d, nl);
  const double kn = E * rec[REC_KA], ks = alpha * kn;
  const double Fn = kn * dn, cn = Fn - ks * dn;
  for (int k = 0; k < 3; k++) F[k] = ks * fk.d[k] + cn * nl[k];

  // relative rotation of B with respect to A, in A's body frame
  double qr[4], qd[4], th[3];
  quat_conj_mul(qA, qB, qr);
  const double q0c[4] = {rec[REC_Q0], -rec[REC_Q0 + 1], -rec[REC_Q0 + 2], -rec[REC_Q0 + 3]};
  quat_mul(qr, q0c, qd);
  quat_to_rotvec(qd, th);
  const double *nb = rec + REC_N, *sb = rec + REC_S;
  double tb[3];
  cross(nb, sb, tb);
  const double thn = dot(th, nb), ths = dot(th, sb), tht = dot(th, tb);
  const double Mn = alpha * E * rec[REC_KJ] * thn;
  const double Ms = E * (rec[REC_KTT] * ths - rec[REC_KST] * tht);
  const double Mt = E * (-rec[REC_KST] * ths + rec[REC_KSS] * tht);

  // lab-frame moment on A; forces act at the midpoint of the two facet points
  // so that the pair conserves angular momentum exactly
  double M[3];
  for (int k = 0; k < 3; k++) M[k] = Mn * nl[k] + Ms * sl[k] + Mt * tl[k];
  if (TRACTION) {
    if (Sab) {
      const double *S = Sab, ha = 0.5 * rec[REC_AREA];
      Ff[0] = ha * (S[0] * nl[0] + S[3] * nl[1] + S[4] * nl[2]);
      Ff[1] = ha * (S[3] * nl[0] + S[1] * nl[1] + S[5] * nl[2]);
      Ff[2] = ha * (S[4] * nl[0] + S[5] * nl[1] + S[2] * nl[2]);
    } else
      Ff[0] = Ff[1] = Ff[2] = 0.0;
    const double Ft[3] = {F[0] + Ff[0], F[1] + Ff[1], F[2] + Ff[2]};
    facet_torques(fk, Ft, M, TA, TB);
  } else
    facet_torques(fk, F, M, TA, TB);

  if (state) {
    const double ds = dot(fk.d, sl), dt = dot(fk.d, tl), Fs = ks * ds, Ft = ks * dt;
    *state = {dn, ds, dt, thn, ths, tht, Fn, Fs, Ft, Mn, Ms, Mt,
              {Fs * sl[0] + Ft * tl[0], Fs * sl[1] + Ft * tl[1], Fs * sl[2] + Ft * tl[2]}};
  }
  // energy: the in-plane part of the jump is d - dn n
  return 0.5 * (Fn * dn + ks * (dot(fk.d, fk.d) - dn * dn) + Mn * thn + Ms * ths + Mt * tht);
}

/* Forces and torques of one RBSN bond.
   xA, xB: centres; RA, RB: rotation matrices (body -> lab, row-major);
   qA, qB: the quaternions; E: E_R; alpha: shear/torsion ratio.
   Outputs: F = force on A (B gets -F), TA, TB torques, returns the energy.
   facet (optional): the force point (the midpoint of the two facet points) and
   the lab-frame normal, 6 values, for fix fictitious-stress. */
LDEM_HOT double rbsn_bond(const double *rec, double E, double alpha, const double *xA,
                          const double *xB, const double *RA, const double *RB,
                          const double *qA, const double *qB, double *F, double *TA,
                          double *TB, BondState *state = nullptr, double *facet = nullptr)
{
  return rbsn_bond_impl<false>(rec, E, alpha, xA, xB, RA, RB, qA, qB, F, TA, TB, state, facet,
                               nullptr, nullptr);
}

/* The spring forces of an intact bond and the fictitious facet force Ff (above) on A, at
   the same point; F: the spring force on A (the total is F + Ff), TA, TB: the torques of
   the total; returns the spring energy.  state, facet: as rbsn_bond's (the spring's state
   and the force point and normal), where asked for. */
LDEM_HOT double rbsn_bond_traction(const double *rec, double E, double alpha, const double *xA,
                                   const double *xB, const double *RA, const double *RB,
                                   const double *qA, const double *qB, const double *Sab,
                                   double *F, double *Ff, double *TA, double *TB,
                                   BondState *state = nullptr, double *facet = nullptr)
{
  return rbsn_bond_impl<true>(rec, E, alpha, xA, xB, RA, RB, qA, qB, F, TA, TB, state, facet,
                              Sab, Ff);
}

}    // namespace LDEM

#endif
