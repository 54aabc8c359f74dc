/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix nve/grain (see fix_nve_grain.h, doc/fix_nve_grain.rst)
------------------------------------------------------------------------- */

#include "fix_nve_grain.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "error.h"
#include "update.h"
#include "math_extra.h"

#include <cmath>

using namespace LAMMPS_NS;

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
      MathExtra::mq_to_omega(angmom[i], quat[i], inertia[i], omega[i]);
      MathExtra::richardson(quat[i], angmom[i], omega[i], inertia[i], dtq);
      // half-step spin at the new orientation: what the forces of this step see
      MathExtra::mq_to_omega(angmom[i], quat[i], inertia[i], omega[i]);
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
      MathExtra::mq_to_omega(angmom[i], quat[i], inertia[i], omega[i]);
    }
}
