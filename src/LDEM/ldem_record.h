/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Operations on an RBSN bond record (layout in ldem_rbsn.h) that a grain
   split needs.  Header-only and free of LAMMPS (unit-tested on its own).

   End convention: end A of a record is the grain with the smaller atom ID;
   order_ends() is the one place that applies it.

     change_frame  one end's grain gets a new body frame (a split child has
                   its own centroid and principal axes): every body-frame
                   quantity of that end is re-expressed; the lab-frame
                   kinematics, hence every force and moment, are unchanged
                   to round-off.
     swap_ends     A and B exchange roles (a child with a new, larger ID
                   takes over the end of a grain with a smaller ID than its
                   partner).  The facet frame, attached to A, moves to the new
                   A: with alpha = 1 the spring force is unchanged to round-off;
                   the moments and the facet-frame components of the force
                   change at second order in the relative rotation of the two
                   grains since the reference state.
     split_part    one of the two parts of a facet that the split plane cuts:
                   its area fraction, its centroid offset and its second
                   moments.  The parts' forces sum exactly to the whole facet's
                   force (springs are linear in the jump, and the jump is
                   affine over the facet); their moments sum to the whole
                   facet's to first order in the relative rotation
                   (parallel-axis theorem).  A broken facet's contact
                   stiffness is shared by area (REC_KW).  The estimator
                   weights of the symmetric fictitious stress (REC_GA, REC_GB)
                   belong to the whole facet: a part has none.
     drop_weights  one end's grain is a split child: its estimator weights
                   (made for the parent's polyhedron) no longer apply.
------------------------------------------------------------------------- */

#ifndef LDEM_RECORD_H
#define LDEM_RECORD_H

#include "ldem_rbsn.h"

#include <cmath>
#include <utility>

namespace LDEM {
namespace record {

  enum End { END_A = 0, END_B = 1 };

  // order the two local indices of a bond so that a is end A (smaller ID)
  // returns whether the two were swapped
  template <typename T> inline bool order_ends(const T *tag, int &a, int &b)
  {
    if (tag[a] > tag[b]) {
      std::swap(a, b);
      return true;
    }
    return false;
  }

  // which end of a bond between grains with IDs `self` and `other` is `self`
  template <typename T> inline int end_of(T self, T other)
  {
    return self < other ? END_A : END_B;
  }

  /* The grain at `end` gets a new body frame.  Q (row-major) maps old body
     coordinates to new ones, o is the old centre in the new body frame:
       p_new = Q p_old + o,   Q = R_new^T R_old,   o = R_new^T (x_old - x_new).
     rq is the unit quaternion of R_old^T R_new (q_new = q_old * rq). */
  inline void change_frame(double *rec, int end, const double *Q, const double *o,
                           const double *rq)
  {
    auto vec = [&](int idx) {
      double v[3];
      rbsn::matvec(Q, rec + idx, v);
      for (int k = 0; k < 3; k++) rec[idx + k] = v[k];
    };
    auto point = [&](int idx) {
      double v[3];
      rbsn::matvec(Q, rec + idx, v);
      for (int k = 0; k < 3; k++) rec[idx + k] = v[k] + o[k];
    };
    double q[4];
    if (end == END_A) {
      vec(REC_N);
      vec(REC_S);
      point(REC_ARMA);
      point(REC_PA);
      vec(REC_GA);
      rbsn::quat_conj_mul(rq, rec + REC_Q0, q);    // q0' = rq^* q0
    } else {
      point(REC_ARMB);
      point(REC_PB);
      vec(REC_NB);
      vec(REC_GB);
      rbsn::quat_mul(rec + REC_Q0, rq, q);    // q0' = q0 rq
    }
    for (int k = 0; k < 4; k++) rec[REC_Q0 + k] = q[k];
  }

  /* A and B exchange roles.  R0 = R(q0) maps B-body to A-body coordinates at
     the reference state; the new facet frame is (-n, R0^T s, -R0^T t) in the
     new A's (old B's) body frame, so Jst and the s-slip change sign. */
  inline void swap_ends(double *rec)
  {
    double R0[9];
    rbsn::quat_to_mat(rec + REC_Q0, R0);
    double s_new[3];
    for (int k = 0; k < 3; k++)
      s_new[k] = R0[k] * rec[REC_S] + R0[3 + k] * rec[REC_S + 1] + R0[6 + k] * rec[REC_S + 2];
    for (int k = 0; k < 3; k++) {
      const double n_old = rec[REC_N + k];
      rec[REC_N + k] = -rec[REC_NB + k];
      rec[REC_NB + k] = -n_old;
      rec[REC_S + k] = s_new[k];
      std::swap(rec[REC_ARMA + k], rec[REC_ARMB + k]);
      std::swap(rec[REC_PA + k], rec[REC_PB + k]);
      std::swap(rec[REC_GA + k], rec[REC_GB + k]);
    }
    std::swap(rec[REC_GOKA], rec[REC_GOKB]);
    rec[REC_KST] = -rec[REC_KST];
    for (int k = 1; k < 4; k++) rec[REC_Q0 + k] = -rec[REC_Q0 + k];
    rec[REC_SLIP] = -rec[REC_SLIP];
  }

  /* One part of a cut facet, described from grain P (the grain being split,
     at end `end` of rec) in P's body frame: w = part area / facet area,
     dc = part centroid - facet centroid, S = its area second-moment tensor
     int (x - c_part)(x - c_part)^T dA (3x3 row-major).  Writes the part's
     record to out (which may be rec itself). */
  inline void split_part(const double *rec, int end, double w, const double *dc, const double *S,
                         double *out)
  {
    double r[REC_SIZE];
    for (int k = 0; k < REC_SIZE; k++) r[k] = rec[k];
    double R0[9];
    rbsn::quat_to_mat(r + REC_Q0, R0);
    // the offset in both body frames, and the facet frame (s, t) in P's frame
    double dA[3], dB[3], sP[3], tP[3];
    if (end == END_A) {
      for (int k = 0; k < 3; k++) {
        dA[k] = dc[k];
        sP[k] = r[REC_S + k];
      }
      for (int k = 0; k < 3; k++) dB[k] = R0[k] * dc[0] + R0[3 + k] * dc[1] + R0[6 + k] * dc[2];
      rbsn::cross(r + REC_N, sP, tP);
    } else {
      rbsn::matvec(R0, dc, dA);
      for (int k = 0; k < 3; k++) {
        dB[k] = dc[k];
        sP[k] = R0[k] * r[REC_S] + R0[3 + k] * r[REC_S + 1] + R0[6 + k] * r[REC_S + 2];
      }
      rbsn::cross(r + REC_NB, sP, tP);
    }
    double Ss[3], St[3];
    rbsn::matvec(S, sP, Ss);
    rbsn::matvec(S, tP, St);
    const double Jss = rbsn::dot(sP, Ss), Jtt = rbsn::dot(tP, St), Jst = rbsn::dot(sP, St);
    const double h = r[REC_H];
    const double area = w * r[REC_AREA];
    r[REC_KA] = area / h;
    r[REC_KJ] = (Jss + Jtt) / h;
    r[REC_KSS] = Jss / h;
    r[REC_KTT] = Jtt / h;
    r[REC_KST] = Jst / h;
    for (int k = 0; k < 3; k++) {
      r[REC_ARMA + k] += dA[k];
      r[REC_ARMB + k] += dB[k];
    }
    r[REC_AREA] = area;
    r[REC_IA] = 1.0 / area;
    r[REC_IA15] = r[REC_IA] / std::sqrt(area);
    r[REC_KW] *= w;
    // the estimator weights were the whole facet's: neither end keeps them
    r[REC_GOKA] = r[REC_GOKB] = 0.0;
    for (int k = 0; k < REC_SIZE; k++) out[k] = r[k];
  }

  /* The grain at `end` no longer has the polyhedron its estimator weights were
     made for (a split child): its end falls back to the least-squares estimate. */
  inline void drop_weights(double *rec, int end)
  {
    rec[end == END_A ? REC_GOKA : REC_GOKB] = 0.0;
  }

}    // namespace record
}    // namespace LDEM

#endif
