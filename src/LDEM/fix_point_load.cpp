/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix point/load: a force at a material point of a grain (force + torque),
   or a uniform pressure on a circular pad shared by the grains under it.
------------------------------------------------------------------------- */

#include "fix_point_load.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "comm.h"
#include "error.h"
#include "group.h"
#include "math_const.h"
#include "memory.h"
#include "update.h"

#include "ldem_polyhedron.h"

#include <cmath>
#include <cstring>
#include <map>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
// a lab-frame point p in the body frame of grain i, and a body-frame arm in the lab frame
LDEM::Vec3 to_body(const Atom *atom, int i, const LDEM::Vec3 &p)
{
  const double *xi = atom->x[i];
  return LDEM::quat_to_rotation(atom->quat[i]).transpose() *
      (p - LDEM::Vec3(xi[0], xi[1], xi[2]));
}

LDEM::Vec3 to_lab(const Atom *atom, int i, const double *arm)
{
  return LDEM::quat_to_rotation(atom->quat[i]) * LDEM::Vec3(arm[0], arm[1], arm[2]);
}
}    // namespace

/* ----------------------------------------------------------------------
   fix ID group point/load x y z fx fy fz [radius R] [points N]
------------------------------------------------------------------------- */

FixPointLoad::FixPointLoad(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), radius(0.0), npoints(1), nload(0), tags(nullptr), share(nullptr),
    arm(nullptr), depth(0.0), now_flag(0), avec(nullptr)
{
  if (narg < 9) utils::missing_cmd_args(FLERR, "fix point/load x y z fx fy fz", error);
  for (int k = 0; k < 3; k++) {
    point[k] = utils::numeric(FLERR, arg[3 + k], false, lmp);
    force[k] = utils::numeric(FLERR, arg[6 + k], false, lmp);
  }
  int npoints_given = 0;
  for (int iarg = 9; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg)
      utils::missing_cmd_args(FLERR, fmt::format("fix point/load {}", arg[iarg]), error);
    if (strcmp(arg[iarg], "radius") == 0) {
      radius = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(radius > 0.0))
        error->all(FLERR, "Fix point/load radius must be > 0 (the pad's radius), not {}",
                   arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "points") == 0) {
      npoints_given = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (npoints_given < 1 || npoints_given > 1000000)
        error->all(FLERR, "Fix point/load points must be 1 ... 1000000, not {}", arg[iarg + 1]);
    } else
      error->all(FLERR, "Unknown fix point/load keyword {} (radius, points)", arg[iarg]);
  }
  if (npoints_given && radius == 0.0)
    error->all(FLERR, "Fix point/load points needs radius (the points cover a pad)");
  if (radius > 0.0) {
    npoints = npoints_given ? npoints_given : 256;
    if (force[0] == 0.0 && force[1] == 0.0 && force[2] == 0.0)
      error->all(FLERR, "Fix point/load radius needs a non-zero force (the pad lies normal "
                 "to it)");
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

FixPointLoad::~FixPointLoad()
{
  memory->destroy(tags);
  memory->destroy(share);
  memory->destroy(arm);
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

void FixPointLoad::allocate(int n)
{
  memory->destroy(tags);
  memory->destroy(share);
  memory->destroy(arm);
  nload = n;
  memory->create(tags, n, "point/load:tags");
  memory->create(share, n, "point/load:share");
  memory->create(arm, n, 3, "point/load:arm");
}

/* ----------------------------------------------------------------------
   the loaded grains.  The quadrature points: the point itself, or npoints
   points of equal weight covering the pad (the disc of the given radius
   about the point, normal to the force) evenly, a Vogel sunflower (point k
   at radius R sqrt((k + 1/2)/n), turned by the golden angle) shifted so that
   its mean is the centre: the resultant of the shares acts on the centre.
   Each point belongs to the grain of the group that holds it: the largest
   signed distance of the point inside the grain's polyhedron (0 on its
   surface); ties go to the smaller ID.  A grain's share is the fraction of
   the points it holds, applied at their centroid (the resultant of their
   forces), stored in its body frame.  Done once, at the first setup.
------------------------------------------------------------------------- */

void FixPointLoad::choose_grains()
{
  const int n = npoints;
  std::vector<LDEM::Vec3> q(n, LDEM::Vec3(point[0], point[1], point[2]));
  if (radius > 0.0) {
    const LDEM::Vec3 e3 = LDEM::Vec3(force[0], force[1], force[2]).normalized();
    const LDEM::Vec3 a = std::fabs(e3[0]) < 0.9 ? LDEM::Vec3(1, 0, 0) : LDEM::Vec3(0, 1, 0);
    const LDEM::Vec3 e1 = (a - a.dot(e3) * e3).normalized();
    const LDEM::Vec3 e2 = e1.cross(e3);    // (e1, e2) = (x, y) for a downward force
    const double golden = MathConst::MY_PI * (3.0 - sqrt(5.0));
    LDEM::Vec3 mean = LDEM::Vec3::Zero();
    std::vector<LDEM::Vec3> off(n);
    for (int k = 0; k < n; k++) {
      const double r = radius * sqrt((k + 0.5) / n), phi = k * golden;
      off[k] = r * cos(phi) * e1 + r * sin(phi) * e2;
      mean += off[k] / n;
    }
    for (int k = 0; k < n; k++) q[k] += off[k] - mean;
  }

  const int nlocal = atom->nlocal;
  double **x = atom->x;
  std::vector<double> best(n, -INFINITY), gbest(n);
  std::vector<tagint> btag(n, 0), mine(n), gtag(n);
  double size = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    const LDEM::ConvexPolyhedron &poly = avec->shape[i].poly;
    size = std::max(size, cbrt(avec->volume[i]));
    const LDEM::Vec3 xi(x[i][0], x[i][1], x[i][2]);
    const double reach = poly.max_distance(LDEM::Vec3::Zero());
    const LDEM::Mat3 R = LDEM::quat_to_rotation(atom->quat[i]);
    for (int k = 0; k < n; k++) {
      const LDEM::Vec3 dx = q[k] - xi;
      // a point farther from the centroid than every vertex is outside the grain
      if (dx.norm() > reach * (1.0 + 1e-9)) continue;
      const double d = poly.inscribed_radius(R.transpose() * dx);
      if (d > best[k] || (d == best[k] && atom->tag[i] < btag[k])) {
        best[k] = d;
        btag[k] = atom->tag[i];
      }
    }
  }
  MPI_Allreduce(best.data(), gbest.data(), n, MPI_DOUBLE, MPI_MAX, world);
  for (int k = 0; k < n; k++) mine[k] = (best[k] == gbest[k] && btag[k] > 0) ? btag[k] : MAXTAGINT;
  MPI_Allreduce(mine.data(), gtag.data(), n, MPI_LMP_TAGINT, MPI_MIN, world);
  double gsize;
  MPI_Allreduce(&size, &gsize, 1, MPI_DOUBLE, MPI_MAX, world);
  for (int k = 0; k < n; k++) {
    if (gtag[k] != MAXTAGINT && gbest[k] > -1e-9 * gsize) continue;
    // nothing holds the point: how far the nearest grain is, for the message
    double near = -INFINITY, gnear;
    for (int i = 0; i < nlocal; i++)
      if (atom->mask[i] & groupbit) {
        near = std::max(near, avec->shape[i].poly.inscribed_radius(to_body(atom, i, q[k])));
      }
    MPI_Allreduce(&near, &gnear, 1, MPI_DOUBLE, MPI_MAX, world);
    const double away = std::isfinite(gnear) ? -gnear : INFINITY;
    if (radius == 0.0)
      error->all(FLERR, "Fix point/load {}: no grain of group {} holds the point ({}, {}, {}) "
                 "(the nearest is {:.3g} m away)", id, group->names[igroup], point[0],
                 point[1], point[2], away);
    error->all(FLERR, "Fix point/load {}: the point ({:.6g}, {:.6g}, {:.6g}) of the pad of "
               "radius {} about ({}, {}, {}) lies outside every grain of group {} (the "
               "nearest is {:.3g} m away): the pad must lie on the grains' surface (a smaller "
               "radius, or the centre further from an edge)", id, q[k][0], q[k][1], q[k][2],
               radius, point[0], point[1], point[2], group->names[igroup], away);
  }

  // each point in its grain's body frame, from the grain's owner
  std::vector<double> pb(3 * n, 0.0), gpb(3 * n);
  for (int k = 0; k < n; k++) {
    const int i = atom->map(gtag[k]);
    if (i < 0 || i >= nlocal) continue;
    const LDEM::Vec3 v = to_body(atom, i, q[k]);
    for (int c = 0; c < 3; c++) pb[3 * k + c] = v[c];
  }
  MPI_Allreduce(pb.data(), gpb.data(), 3 * n, MPI_DOUBLE, MPI_SUM, world);

  // per grain (in ID order, the same on every rank): the share and the centroid
  std::map<tagint, std::vector<int>> held;
  for (int k = 0; k < n; k++) held[gtag[k]].push_back(k);
  allocate((int) held.size());
  depth = INFINITY;
  int g = 0;
  for (const auto &h : held) {
    tags[g] = h.first;
    share[g] = (double) h.second.size() / n;
    for (int c = 0; c < 3; c++) {
      double s = 0.0;
      for (int k : h.second) s += gpb[3 * k + c];
      arm[g][c] = s / h.second.size();
    }
    for (int k : h.second) depth = std::min(depth, gbest[k]);
    g++;
  }

  if (comm->me == 0) {
    if (radius == 0.0)
      utils::logmesg(lmp, "Fix point/load {}: grain {} holds the point ({}, {}, {}), {:.3g} m "
                     "inside its surface\n", id, tags[0], point[0], point[1], point[2], depth);
    else {
      std::string list;
      for (int k = 0; k < nload && k < 12; k++)
        list += fmt::format(" {}:{:.4f}", tags[k], share[k]);
      if (nload > 12) list += " ...";
      utils::logmesg(lmp, "Fix point/load {}: a pad of radius {} about ({}, {}, {}), {} points, "
                     "on {} grains (ID:share){}\n", id, radius, point[0], point[1], point[2],
                     npoints, nload, list);
    }
  }
}

void FixPointLoad::setup(int vflag)
{
  if (!nload) choose_grains();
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
  double **f = atom->f, **t = atom->torque;
  for (int g = 0; g < nload; g++) {
    const int i = atom->map(tags[g]);
    if (i < 0 || i >= atom->nlocal) continue;
    const LDEM::Vec3 r = to_lab(atom, i, arm[g]);
    const double fg[3] = {share[g] * force[0], share[g] * force[1], share[g] * force[2]};
    for (int k = 0; k < 3; k++) f[i][k] += fg[k];
    t[i][0] += r[1] * fg[2] - r[2] * fg[1];
    t[i][1] += r[2] * fg[0] - r[0] * fg[2];
    t[i][2] += r[0] * fg[1] - r[1] * fg[0];
  }
}

/* ----------------------------------------------------------------------
   the loaded points now (lab frame), weighted by their shares: the point
   itself for a point load, the centre of pressure of a pad; and the potential
   energy -F . (p - p0) of the constant force (p0: the point given, the mean of
   the pad's points at the start), from the ranks that own the grains
------------------------------------------------------------------------- */

void FixPointLoad::gather()
{
  if (now_flag) return;
  double mine[4] = {0.0, 0.0, 0.0, 0.0};
  for (int g = 0; g < nload; g++) {
    const int i = atom->map(tags[g]);
    if (i < 0 || i >= atom->nlocal) continue;
    const LDEM::Vec3 r = to_lab(atom, i, arm[g]);
    for (int k = 0; k < 3; k++) mine[k] += share[g] * (atom->x[i][k] + r[k]);
    mine[3] += share[g];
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

// 1-3: the (share-weighted) loaded point now; 4: its displacement along the force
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

/* ----------------------------------------------------------------------
   restart: radius, points, depth, the number of loaded grains and per grain
   its ID, share and arm
------------------------------------------------------------------------- */

void FixPointLoad::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    std::vector<double> list = {radius, (double) npoints, depth, (double) nload};
    for (int g = 0; g < nload; g++) {
      list.push_back(ubuf(tags[g]).d);
      list.push_back(share[g]);
      for (int c = 0; c < 3; c++) list.push_back(arm[g][c]);
    }
    int size = list.size() * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list.data(), sizeof(double), list.size(), fp);
  }
}

void FixPointLoad::restart(char *buf)
{
  auto list = (double *) buf;
  if (list[0] != radius || (int) list[1] != npoints)
    error->all(FLERR, "Fix point/load {}: the restart file has radius {} and {} points, the "
               "command radius {} and {} points: re-specify it as it was written", id, list[0],
               (int) list[1], radius, npoints);
  depth = list[2];
  allocate((int) list[3]);
  for (int g = 0; g < nload; g++) {
    const double *p = list + 4 + 5 * g;
    tags[g] = (tagint) ubuf(p[0]).i;
    share[g] = p[1];
    for (int c = 0; c < 3; c++) arm[g][c] = p[2 + c];
  }
}
