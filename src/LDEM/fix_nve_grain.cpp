/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix nve/grain (see fix_nve_grain.h, doc/fix_nve_grain.rst)
------------------------------------------------------------------------- */

#include "fix_nve_grain.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "error.h"
#include "update.h"
#include "ldem_rbsn.h"

#include <cmath>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   the rotation update of fix nve/asphere (MathExtra::mq_to_omega,
   MathExtra::richardson), the same arithmetic apart from the inverse
   moments, made once per grain per half step instead of once per use (the
   update was a tenth of a plain step, and a third of it went away)
------------------------------------------------------------------------- */

namespace {

// inverse principal moments (0 for a zero moment, as mq_to_omega treats it)
inline void inverse_moments(const double *I, double *iI)
{
  for (int k = 0; k < 3; k++) iI[k] = I[k] == 0.0 ? 0.0 : 1.0 / I[k];
}

// space-frame spin from space-frame angular momentum m at orientation q
inline void spin(const double *m, const double *q, const double *iI, double *w)
{
  double R[9];
  LDEM::rbsn::quat_to_mat(q, R);
  const double b0 = (R[0] * m[0] + R[3] * m[1] + R[6] * m[2]) * iI[0];
  const double b1 = (R[1] * m[0] + R[4] * m[1] + R[7] * m[2]) * iI[1];
  const double b2 = (R[2] * m[0] + R[5] * m[1] + R[8] * m[2]) * iI[2];
  const double b[3] = {b0, b1, b2};
  LDEM::rbsn::matvec(R, b, w);
}

// c = (0, w) q, the quaternion rate without its factor 1/2
inline void wq(const double *w, const double *q, double *c)
{
  const double p[4] = {0.0, w[0], w[1], w[2]};
  LDEM::rbsn::quat_mul(p, q, c);
}

// q / |q|.  The quaternions of a step are unit to within (spin x step)^2, so 1/sqrt(n)
// is usually one Newton step from 1, (3 - n) / 2, whose error 3/8 (n - 1)^2 is below
// round-off for |n - 1| < 1e-8; a square root and a division otherwise
inline void normalize(double *q)
{
  const double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double s = std::fabs(n - 1.0) < 1e-8 ? 0.5 * (3.0 - n) : 1.0 / sqrt(n);
  for (int k = 0; k < 4; k++) q[k] *= s;
}

// one full quaternion step of length 2 dtq with the spin w at the half step (Richardson:
// twice two half steps minus one full step); w becomes the spin at the midpoint
inline void richardson(double *q, const double *m, double *w, const double *iI, double dtq)
{
  double c[4], qfull[4], qhalf[4];
  wq(w, q, c);
  for (int k = 0; k < 4; k++) {
    qfull[k] = q[k] + dtq * c[k];
    qhalf[k] = q[k] + 0.5 * dtq * c[k];
  }
  normalize(qfull);
  normalize(qhalf);
  spin(m, qhalf, iI, w);
  wq(w, qhalf, c);
  for (int k = 0; k < 4; k++) qhalf[k] += 0.5 * dtq * c[k];
  normalize(qhalf);
  for (int k = 0; k < 4; k++) q[k] = 2.0 * qhalf[k] - qfull[k];
  normalize(q);
}

}    // namespace

/* ---------------------------------------------------------------------- */

FixNVEGrain::FixNVEGrain(LAMMPS *_lmp, int narg, char **arg) :
    FixNVE(_lmp, narg, arg), dtq(0.0), avec(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal fix nve/grain command: it takes no arguments");
}

/* ---------------------------------------------------------------------- */

void FixNVEGrain::init()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Fix nve/grain requires atom_style grain");
  FixNVE::init();
}

/* ---------------------------------------------------------------------- */

void FixNVEGrain::initial_integrate(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **angmom = atom->angmom;
  double **torque = atom->torque;
  double **quat = atom->quat;
  double **inertia = avec->inertia;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  int nlocal = atom->nlocal;
  if (igroup == atom->firstgroup) nlocal = atom->nfirst;

  double *radius = atom->radius;
  dtq = 0.5 * dtv;
  const double dt2 = dtv * dtv;
  int unstable = -1;

  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      const double dtfm = dtf / rmass[i];
      v[i][0] += dtfm * f[i][0];
      v[i][1] += dtfm * f[i][1];
      v[i][2] += dtfm * f[i][2];
      x[i][0] += dtv * v[i][0];
      x[i][1] += dtv * v[i][1];
      x[i][2] += dtv * v[i][2];
      // a grain that moves half its contact radius in one step: the integration has
      // left the stable range (no contact or bond survives such a step)
      if ((v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]) * dt2 >
          0.25 * radius[i] * radius[i])
        unstable = i;

      angmom[i][0] += dtf * torque[i][0];
      angmom[i][1] += dtf * torque[i][1];
      angmom[i][2] += dtf * torque[i][2];

      // omega at the half step from the half-step angmom and current q,
      // then a full quaternion step (Richardson iteration, normalised)
      double iI[3];
      inverse_moments(inertia[i], iI);
      spin(angmom[i], quat[i], iI, omega[i]);
      richardson(quat[i], angmom[i], omega[i], iI, dtq);
      // half-step spin at the new orientation: what the forces of this step see
      spin(angmom[i], quat[i], iI, omega[i]);
    }
  if (unstable >= 0) blow_up(unstable);
}

/* ----------------------------------------------------------------------
   stop a run that blows up, with the time step in the message
------------------------------------------------------------------------- */

void FixNVEGrain::blow_up(int i)
{
  double **v = atom->v;
  const double speed = sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
  error->one(FLERR, "Fix nve/grain: grain {} moved {:.3g} of its contact radius in one step "
             "(speed {:.3g}) at step {}: the run is unstable. The time step {:.4g} is probably "
             "above the stable step; compare it with compute grain/timestep (use a fraction "
             "of that estimate, e.g. 0.3-0.5)", atom->tag[i], speed * dtv / atom->radius[i],
             speed, update->ntimestep, dtv);
}

/* ---------------------------------------------------------------------- */

void FixNVEGrain::final_integrate()
{
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **angmom = atom->angmom;
  double **torque = atom->torque;
  double **quat = atom->quat;
  double **inertia = avec->inertia;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  int nlocal = atom->nlocal;
  if (igroup == atom->firstgroup) nlocal = atom->nfirst;

  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) {
      const double dtfm = dtf / rmass[i];
      v[i][0] += dtfm * f[i][0];
      v[i][1] += dtfm * f[i][1];
      v[i][2] += dtfm * f[i][2];
      angmom[i][0] += dtf * torque[i][0];
      angmom[i][1] += dtf * torque[i][1];
      angmom[i][2] += dtf * torque[i][2];
      double iI[3];
      inverse_moments(inertia[i], iI);
      spin(angmom[i], quat[i], iI, omega[i]);
    }
}
