/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix point/load: a force at a material point of a grain (force + torque).
------------------------------------------------------------------------- */

#include "fix_point_load.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "comm.h"
#include "error.h"
#include "group.h"
#include "update.h"

#include "ldem_polyhedron.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ----------------------------------------------------------------------
   fix ID group point/load x y z fx fy fz
------------------------------------------------------------------------- */

FixPointLoad::FixPointLoad(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), grain(0), depth(0.0), now_flag(0), avec(nullptr)
{
  if (narg != 9) utils::missing_cmd_args(FLERR, "fix point/load x y z fx fy fz", error);
  for (int k = 0; k < 3; k++) {
    point[k] = utils::numeric(FLERR, arg[3 + k], false, lmp);
    force[k] = utils::numeric(FLERR, arg[6 + k], false, lmp);
    pbody[k] = 0.0;
  }
  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
  energy_global_flag = 1;
  vector_flag = 1;
  size_vector = 4;
  extvector = 0;
  restart_global = 1;
  dynamic_group_allow = 0;
  respa_level_support = 0;
  for (int k = 0; k < 4; k++) now[k] = 0.0;
}

int FixPointLoad::setmask()
{
  return POST_FORCE | MIN_POST_FORCE;
}

void FixPointLoad::init()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Fix point/load requires atom_style grain");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "Fix point/load requires an atom map (atom_modify map array or hash)");
}

/* ----------------------------------------------------------------------
   the grain of the group that holds the point: the largest signed distance
   of the point inside its polyhedron (0 on its surface); ties go to the
   smaller ID.  Done once, at the first setup (and kept in restart files).
------------------------------------------------------------------------- */

void FixPointLoad::choose_grain()
{
  const int nlocal = atom->nlocal;
  double **x = atom->x;
  double best = -INFINITY, size = 0.0;
  tagint besttag = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    const LDEM::Mat3 R = LDEM::quat_to_rotation(atom->quat[i]);
    const LDEM::Vec3 pb =
        R.transpose() * LDEM::Vec3(point[0] - x[i][0], point[1] - x[i][1], point[2] - x[i][2]);
    const double d = avec->shape[i].poly.inscribed_radius(pb);
    if (d > best || (d == best && atom->tag[i] < besttag)) {
      best = d;
      besttag = atom->tag[i];
      size = cbrt(avec->volume[i]);
    }
  }
  double gbest;
  MPI_Allreduce(&best, &gbest, 1, MPI_DOUBLE, MPI_MAX, world);
  tagint mine = (best == gbest && besttag > 0) ? besttag : MAXTAGINT, gtag;
  MPI_Allreduce(&mine, &gtag, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  double gsize;
  MPI_Allreduce(&size, &gsize, 1, MPI_DOUBLE, MPI_MAX, world);
  if (gtag == MAXTAGINT || !(gbest > -1e-9 * gsize))
    error->all(FLERR, "Fix point/load {}: no grain of group {} holds the point ({}, {}, {}) "
               "(the nearest is {:.3g} m away)", id, group->names[igroup], point[0], point[1],
               point[2], std::isfinite(gbest) ? -gbest : INFINITY);
  grain = gtag;
  depth = gbest;
  double pb[3] = {0.0, 0.0, 0.0};
  const int i = atom->map(grain);
  if (i >= 0 && i < nlocal) {
    const LDEM::Mat3 R = LDEM::quat_to_rotation(atom->quat[i]);
    const LDEM::Vec3 v =
        R.transpose() * LDEM::Vec3(point[0] - x[i][0], point[1] - x[i][1], point[2] - x[i][2]);
    for (int k = 0; k < 3; k++) pb[k] = v[k];
  }
  MPI_Allreduce(pb, pbody, 3, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix point/load {}: grain {} holds the point ({}, {}, {}), {:.3g} m "
                   "inside its surface\n", id, grain, point[0], point[1], point[2], depth);
}

void FixPointLoad::setup(int vflag)
{
  if (!grain) choose_grain();
  post_force(vflag);
}

void FixPointLoad::min_setup(int vflag)
{
  setup(vflag);
}

void FixPointLoad::min_post_force(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixPointLoad::post_force(int /*vflag*/)
{
  now_flag = 0;
  const int i = atom->map(grain);
  if (i < 0 || i >= atom->nlocal) return;
  const LDEM::Mat3 R = LDEM::quat_to_rotation(atom->quat[i]);
  const LDEM::Vec3 r = R * LDEM::Vec3(pbody[0], pbody[1], pbody[2]);
  double **f = atom->f, **t = atom->torque;
  for (int k = 0; k < 3; k++) f[i][k] += force[k];
  t[i][0] += r[1] * force[2] - r[2] * force[1];
  t[i][1] += r[2] * force[0] - r[0] * force[2];
  t[i][2] += r[0] * force[1] - r[1] * force[0];
}

/* ----------------------------------------------------------------------
   the point now (lab frame) and the potential energy -F . (p - p0) of the
   constant force, from the rank that owns the grain
------------------------------------------------------------------------- */

void FixPointLoad::gather()
{
  if (now_flag) return;
  double mine[4] = {0.0, 0.0, 0.0, 0.0};
  const int i = grain ? atom->map(grain) : -1;
  if (i >= 0 && i < atom->nlocal) {
    const LDEM::Mat3 R = LDEM::quat_to_rotation(atom->quat[i]);
    const LDEM::Vec3 r = R * LDEM::Vec3(pbody[0], pbody[1], pbody[2]);
    for (int k = 0; k < 3; k++) mine[k] = atom->x[i][k] + r[k];
    mine[3] = 1.0;
  }
  MPI_Allreduce(mine, now, 4, MPI_DOUBLE, MPI_SUM, world);
  if (now[3] == 0.0)
    for (int k = 0; k < 3; k++) now[k] = point[k];    // before the first run
  now_flag = 1;
}

double FixPointLoad::compute_scalar()
{
  gather();
  double e = 0.0;
  for (int k = 0; k < 3; k++) e -= force[k] * (now[k] - point[k]);
  return e;
}

// 1-3: the point now; 4: its displacement along the force
double FixPointLoad::compute_vector(int n)
{
  gather();
  if (n < 3) return now[n];
  const double fn = sqrt(force[0] * force[0] + force[1] * force[1] + force[2] * force[2]);
  if (fn == 0.0) return 0.0;
  double u = 0.0;
  for (int k = 0; k < 3; k++) u += (now[k] - point[k]) * force[k];
  return u / fn;
}

/* ---------------------------------------------------------------------- */

void FixPointLoad::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[5] = {ubuf(grain).d, pbody[0], pbody[1], pbody[2], depth};
    int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 5, fp);
  }
}

void FixPointLoad::restart(char *buf)
{
  auto list = (double *) buf;
  grain = (tagint) ubuf(list[0]).i;
  for (int k = 0; k < 3; k++) pbody[k] = list[1 + k];
  depth = list[4];
}
