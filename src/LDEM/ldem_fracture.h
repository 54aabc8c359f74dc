/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Facet-bond fracture criteria and the frictional contact of a broken
   facet.  Header-only and free of LAMMPS (unit-tested on its own).

   Criteria (equal-area disk, R = sqrt(A/pi), I = A^2/(4 pi), J = A^2/(2 pi)):
     mode I  : sigma_max = Fn/A + 4 sqrt(pi) |M_b| / A^1.5 >= sigma_t
     mode II : tau_max   = |F_sh|/A + 2 sqrt(pi) |Mn| / A^1.5
                         >= c + <-Fn>/A tan(phi)
   Fn > 0 is tension; M_b = (Ms, Mt) is the bending moment, Mn the twist.

   Facet contact (after rupture): the same two facet points as the bond,
   compression-only normal spring kc, tangential spring kt with Coulomb
   slip (mu), no moments.  History per facet: the normal offset g at which
   the contact closes and the slip (ps, pt), both in the facet frame.
------------------------------------------------------------------------- */

#ifndef LDEM_FRACTURE_H
#define LDEM_FRACTURE_H

#include "ldem_rbsn.h"

#include <cmath>

namespace LDEM {

// bond states (record entry REC_STATE)
enum BondStateFlag { BOND_INTACT = 0, BOND_BROKEN_TENSION = 1, BOND_BROKEN_SHEAR = 2 };

struct FractureParams {
  double sigma_t;    // tensile strength
  double c;          // cohesion
  double tanphi;     // tan of the friction angle of the bond
};

struct ContactParams {
  double kc;    // normal contact stiffness (force / length)
  double kt;    // tangential contact stiffness (force / length)
  double mu;    // residual friction coefficient
};

namespace fracture {

  constexpr double SQRT_PI = 1.7724538509055160273;

  // extreme-fibre stresses of the equal-area disk
  inline double disk_sigma_max(double A, double Fn, double Ms, double Mt)
  {
    return Fn / A + 4.0 * SQRT_PI * std::sqrt(Ms * Ms + Mt * Mt) / (A * std::sqrt(A));
  }

  inline double disk_tau_max(double A, double Fs, double Ft, double Mn)
  {
    return std::sqrt(Fs * Fs + Ft * Ft) / A + 2.0 * SQRT_PI * std::fabs(Mn) / (A * std::sqrt(A));
  }

  // BOND_INTACT, or the mode of failure (tension checked first)
  inline int check(const FractureParams &p, double A, double Fn, double Fs, double Ft, double Mn,
                   double Ms, double Mt)
  {
    if (disk_sigma_max(A, Fn, Ms, Mt) >= p.sigma_t) return BOND_BROKEN_TENSION;
    const double strength = p.c + (Fn < 0.0 ? -Fn / A * p.tanphi : 0.0);
    if (disk_tau_max(A, Fs, Ft, Mn) >= strength) return BOND_BROKEN_SHEAR;
    return BOND_INTACT;
  }

  /* The same criteria without square roots or divisions, for the bond loop:
     iA = 1/A, iA15 = 1/A^1.5 (stored in the bond record).  Each criterion
     "a |u| + b >= s" is tested as "r = s - b <= 0 or a^2 u^2 >= r^2". */
  /* The moment terms of the two criteria, which fix fictitious-stress does not change:
     bend = (4 sqrt(pi) / A^1.5)^2 (Ms^2 + Mt^2), the square of the peak bending stress,
     twist = 2 sqrt(pi) |Mn| / A^1.5, the peak torsional stress. */
  inline double bend_term(double iA15, double Ms, double Mt)
  {
    const double kI = 4.0 * SQRT_PI * iA15;
    return kI * kI * (Ms * Ms + Mt * Mt);
  }
  inline double twist_term(double iA15, double Mn) { return 2.0 * SQRT_PI * std::fabs(Mn) * iA15; }

  // the criteria from the normal force Fn, the squared shear force Fst2 = Fs^2 + Ft^2
  // and the two moment terms
  inline int check_terms(const FractureParams &p, double iA, double Fn, double Fst2, double bend,
                         double twist)
  {
    const double r1 = p.sigma_t - Fn * iA;
    if (r1 <= 0.0 || bend >= r1 * r1) return BOND_BROKEN_TENSION;
    const double strength = p.c + (Fn < 0.0 ? -Fn * iA * p.tanphi : 0.0);
    const double r2 = strength - twist;
    if (r2 <= 0.0 || Fst2 * iA * iA >= r2 * r2) return BOND_BROKEN_SHEAR;
    return BOND_INTACT;
  }

  inline int check_fast(const FractureParams &p, double iA, double iA15, double Fn, double Fs,
                        double Ft, double Mn, double Ms, double Mt)
  {
    return check_terms(p, iA, Fn, Fs * Fs + Ft * Ft, bend_term(iA15, Ms, Mt),
                       twist_term(iA15, Mn));
  }

  /* The criteria on a spring force plus a facet force Ff (lab frame; fix
     fictitious-stress), from what the bond loop keeps of the spring: its normal
     force Fn_s, its shear force T_s (lab frame), the two moment terms; nl: the
     facet normal (lab).  Writes the total normal force Fn and shear force T (lab):
     only Ff's normal part needs projecting, so no facet frame is needed. */
  inline int check_total(const FractureParams &p, double iA, double Fn_s, const double *T_s,
                         double bend, double twist, const double *Ff, const double *nl,
                         double &Fn, double *T)
  {
    const double fn = Ff[0] * nl[0] + Ff[1] * nl[1] + Ff[2] * nl[2];
    Fn = Fn_s + fn;
    for (int k = 0; k < 3; k++) T[k] = T_s[k] + Ff[k] - fn * nl[k];
    return check_terms(p, iA, Fn, T[0] * T[0] + T[1] * T[1] + T[2] * T[2], bend, twist);
  }

  // scale the shear force (Ts, Tt) back to the Coulomb limit Tmax if it exceeds it
  inline void coulomb_cap(double Tmax, double &Ts, double &Tt)
  {
    const double T = std::sqrt(Ts * Ts + Tt * Tt);
    if (T > Tmax) {
      const double r = T > 0.0 ? Tmax / T : 0.0;
      Ts *= r;
      Tt *= r;
    }
  }

  /* History at the moment of rupture, chosen so that the facet force is as
     continuous as Coulomb's law allows: a compressed facet keeps its normal
     force (the contact closes at the offset g <= 0), the shear force is kept
     up to mu N.  dn, ds, dt: displacement jump; Fn, Fs, Ft: the total facet
     force at rupture (facet frame, tension positive). */
  inline void init_history(const ContactParams &c, double dn, double ds, double dt, double Fn,
                           double Fs, double Ft, double *g, double *ps, double *pt)
  {
    if (Fn < 0.0) {
      *g = dn - Fn / c.kc;
      if (*g > 0.0) *g = 0.0;
    } else
      *g = 0.0;
    const double N = c.kc * (*g - dn) > 0.0 ? c.kc * (*g - dn) : 0.0;
    double Ts = Fs, Tt = Ft;
    coulomb_cap(c.mu * N, Ts, Tt);
    if (c.kt > 0.0) {
      *ps = ds - Ts / c.kt;
      *pt = dt - Tt / c.kt;
    } else {
      *ps = ds;
      *pt = dt;
    }
  }

  /* History of a new contact whose two faces coincide (jump zero) and that
     takes over the facet force (Fn, Fs, Ft) a material plane carried: a
     compressive Fn closes it at the offset g = -Fn/kc > 0 (the faces push
     apart until they have separated by g), the shear force is kept up to
     mu N.  Used for the cleavage plane of a split grain. */
  inline void init_history_preloaded(const ContactParams &c, double Fn, double Fs, double Ft,
                                     double *g, double *ps, double *pt)
  {
    *g = Fn < 0.0 ? -Fn / c.kc : 0.0;
    const double N = Fn < 0.0 ? -Fn : 0.0;
    double Ts = Fs, Tt = Ft;
    coulomb_cap(c.mu * N, Ts, Tt);
    *ps = c.kt > 0.0 ? -Ts / c.kt : 0.0;
    *pt = c.kt > 0.0 ? -Tt / c.kt : 0.0;
  }

  /* Contact force in the facet frame from the jump (dn, ds, dt) and the
     history (updated in place).  Returns Fn (<= 0: compression). */
  inline double contact_law(const ContactParams &c, double dn, double ds, double dt, double g,
                            double *ps, double *pt, double *Fs, double *Ft)
  {
    if (dn >= g) {    // open: no force, the slip follows the faces
      *ps = ds;
      *pt = dt;
      *Fs = *Ft = 0.0;
      return 0.0;
    }
    const double N = c.kc * (g - dn);
    double Ts = c.kt * (ds - *ps), Tt = c.kt * (dt - *pt);
    const double T = std::sqrt(Ts * Ts + Tt * Tt), Tmax = c.mu * N;
    if (T > Tmax) {    // sliding: the elastic part is cut back to the Coulomb limit
      const double r = Tmax / T;
      Ts *= r;
      Tt *= r;
      *ps = ds - Ts / c.kt;
      *pt = dt - Tt / c.kt;
    }
    *Fs = Ts;
    *Ft = Tt;
    return -N;
  }

}    // namespace fracture

/* Force of a broken facet: the facet points and frame of the bond record,
   the contact law above, forces at the midpoint of the two facet points.
   The record's history (REC_GAP, REC_SLIP) is updated; the stiffnesses are
   scaled by the record's share REC_KW.  Outputs as rbsn_bond;
   returns the elastic energy of the contact springs. */
inline double rbsn_contact(double *rec, const ContactParams &cp0, const double *xA, const double *xB,
                           const double *RA, const double *RB, double *F, double *TA, double *TB)
{
  const ContactParams cp = {cp0.kc * rec[REC_KW], cp0.kt * rec[REC_KW], cp0.mu};
  FacetKinematics fk;
  facet_kinematics(rec, xA, xB, RA, RB, fk);
  const double dn = rbsn::dot(fk.d, fk.nl), ds = rbsn::dot(fk.d, fk.sl),
               dt = rbsn::dot(fk.d, fk.tl);
  double Fs, Ft;
  const double Fn = fracture::contact_law(cp, dn, ds, dt, rec[REC_GAP], rec + REC_SLIP,
                                          rec + REC_SLIP + 1, &Fs, &Ft);
  for (int k = 0; k < 3; k++) F[k] = Fn * fk.nl[k] + Fs * fk.sl[k] + Ft * fk.tl[k];
  const double none[3] = {0.0, 0.0, 0.0};    // a contact transmits no moment
  facet_torques(fk, F, none, TA, TB);
  double e = 0.0;
  if (Fn < 0.0) e += 0.5 * Fn * Fn / cp.kc;
  if (cp.kt > 0.0) e += 0.5 * (Fs * Fs + Ft * Ft) / cp.kt;
  return e;
}

}    // namespace LDEM

#endif
