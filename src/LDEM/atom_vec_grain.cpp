/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   atom_style grain (see atom_vec_grain.h and doc/atom_style_grain.rst)
------------------------------------------------------------------------- */

#include "atom_vec_grain.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "modify.h"
#include "update.h"

#include "ldem_rbsn.h"
#include "ldem_sfc.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

using namespace LAMMPS_NS;

static const char *FIX_ID = "LDEM_GRAINS";
static const char *SORT_FIX_ID = "LDEM_SORT";

/* ---------------------------------------------------------------------- */

AtomVecGrain::AtomVecGrain(LAMMPS *_lmp) : AtomVec(_lmp)
{
  mass_type = PER_ATOM;
  molecular = Atom::MOLECULAR;
  bonds_allow = 1;
  bonus_flag = 1;
  size_forward_bonus = size_border_bonus = 0;

  atom->radius_flag = atom->rmass_flag = atom->omega_flag = atom->torque_flag = 1;
  atom->angmom_flag = atom->quat_flag = 1;

  sort_order = SORT_HILBERT;
  sfc_freq = 0;
  sfc_bin = 0.0;
  sfc_next = 0;

  inertia = nullptr;
  volume = nullptr;
  axis = nullptr;
  register_field("grain_inertia", &inertia, Atom::DOUBLE, 3);
  register_field("grain_volume", &volume, Atom::DOUBLE, 0);
  register_field("grain_axis", &axis, Atom::DOUBLE, 3);

  // quat goes to ghosts every step (bonds across ranks need the orientation
  // of both grains); omega and angmom too with comm_modify vel yes, which
  // LAMMPS' granular pair styles require
  fields_grow = {"num_bond", "bond_type", "bond_atom", "nspecial", "special", "radius",
                 "rmass", "omega", "torque", "angmom", "quat", "grain_inertia", "grain_volume",
                 "grain_axis"};
  fields_copy = {"num_bond", "bond_type", "bond_atom", "nspecial", "special", "radius",
                 "rmass", "omega", "angmom", "quat", "grain_inertia", "grain_volume",
                 "grain_axis"};
  fields_comm = {"quat"};
  fields_comm_vel = {"quat", "omega", "angmom"};
  fields_reverse = {"torque"};
  fields_border = {"radius", "rmass", "quat", "grain_volume"};
  fields_border_vel = {"radius", "rmass", "quat", "grain_volume", "omega", "angmom"};
  fields_exchange = {"num_bond", "bond_type", "bond_atom", "nspecial", "special", "radius",
                     "rmass", "omega", "angmom", "quat", "grain_inertia", "grain_volume",
                     "grain_axis"};
  fields_restart = {"num_bond", "bond_type", "bond_atom", "radius", "rmass", "omega",
                    "angmom", "quat", "grain_inertia", "grain_volume", "grain_axis"};
  fields_create = {"num_bond", "nspecial", "radius", "rmass", "omega", "angmom", "quat",
                   "grain_inertia", "grain_volume", "grain_axis"};
  fields_data_atom = {"id", "type", "grain_volume", "rmass", "radius", "x"};
  fields_data_vel = {"id", "v", "angmom"};

  bond_per_atom = 0;
  bond_negative = nullptr;
}

/* ---------------------------------------------------------------------- */

AtomVecGrain::~AtomVecGrain()
{
  delete[] bond_negative;
}

/* ----------------------------------------------------------------------
   add a per-atom array of this style to Atom's list of per-atom fields,
   or point an existing entry (left by an earlier atom_style grain) at it
------------------------------------------------------------------------- */

void AtomVecGrain::register_field(const char *name, void *address, int datatype, int cols)
{
  for (auto &p : atom->peratom)
    if (p.name == name) {
      p.address = address;
      p.datatype = datatype;
      p.cols = cols;
      return;
    }
  atom->add_peratom(name, address, datatype, cols);
}

/* ----------------------------------------------------------------------
   atom_style grain [sort hilbert|bins]; create the fix that reads and writes
   the Grains, Vertices and Faces sections of the data file
------------------------------------------------------------------------- */

void AtomVecGrain::process_args(int narg, char **arg)
{
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "sort") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "atom_style grain sort", error);
      if (strcmp(arg[iarg + 1], "hilbert") == 0)
        sort_order = SORT_HILBERT;
      else if (strcmp(arg[iarg + 1], "bins") == 0)
        sort_order = SORT_BINS;
      else
        error->all(FLERR, "atom_style grain sort {}: unknown order (use hilbert or bins)",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "atom_style grain: unknown keyword {} (the only keyword is sort)",
                 arg[iarg]);
    }
  }
  setup_fields();

  // read_data can hand a data-file section only to a fix that exists before
  // the box does, and LAMMPS refuses to create fixes before the box unless
  // their style is on a fixed list.  LDEM_GRAINS stores nothing and touches
  // no box settings in its constructor, so it is created with the check
  // suspended.  The same happens in read_restart, which re-creates the style.
  if (!modify->get_fix_by_id(FIX_ID)) {
    const int box_exist = domain->box_exist;
    domain->box_exist = 1;
    modify->add_fix(std::string(FIX_ID) + " all GRAIN/DATA");
    domain->box_exist = box_exist;
  }
}

/* ---------------------------------------------------------------------- */

void AtomVecGrain::init()
{
  AtomVec::init();

  // every grain needs its principal moments and its polyhedron
  int nlocal = atom->nlocal;
  bigint nbad = 0, nshape = 0;
  tagint firstbad = 0;
  for (int i = 0; i < nlocal; i++) {
    if (inertia[i][0] <= 0.0 || inertia[i][1] <= 0.0 || inertia[i][2] <= 0.0) {
      if (!nbad) firstbad = atom->tag[i];
      nbad++;
    }
    if (shape[i].poly.empty()) nshape++;
  }
  bigint all[2], mine[2] = {nbad, nshape};
  MPI_Allreduce(mine, all, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  if (all[0]) {
    tagint tbad = firstbad ? firstbad : MAXTAGINT, tmin;
    MPI_Allreduce(&tbad, &tmin, 1, MPI_LMP_TAGINT, MPI_MIN, world);
    error->all(FLERR,
               "atom_style grain: {} grains (first: grain {}) have no positive principal moments "
               "of inertia; is the Grains section missing from the data file, or did read_data "
               "lack 'fix LDEM_GRAINS NULL Grains'?",
               all[0], tmin);
  }
  if (all[1])
    error->all(FLERR,
               "atom_style grain: {} grains have no polyhedron; are the Vertices and Faces "
               "sections missing from the data file, or did read_data lack 'fix LDEM_GRAINS "
               "vertices Vertices fix LDEM_GRAINS faces Faces'?",
               all[1]);

  // the polyhedra must be complete, closed and consistent with the Atoms section
  for (int i = 0; i < nlocal; i++) {
    const std::string why = check_shape(i);
    if (!why.empty())
      error->one(FLERR, "atom_style grain: the polyhedron of grain {} is invalid: {}",
                 atom->tag[i], why);
  }

  for (int i = 0; i < nlocal; i++) omega_from_angmom(i);

  // Spatial sorting of the atoms (memory locality of the bond loop).  LAMMPS sorts in bins
  // of half the pair cutoff, in row-major order, and switches sorting off without a pair
  // style: grains bonded only then stay in data-file order and every bond reads scattered
  // memory (2-5x slower at 1e5 grains).  Here the sort LAMMPS asks for (every 1000 steps
  // by default, or atom_modify sort N binsize) orders the grains along a Hilbert curve
  // through cells of one mean grain size (or atom_modify's bin size), so that bonded
  // neighbours lie close in memory in all three directions.  The style takes the sort over
  // from LAMMPS: fix LDEM_SORT sorts, and LAMMPS' own sort is left with a single bin (it
  // returns at once) by a bin size of 2^600 times the cell size.  atom->sortfreq and
  // atom->userbinsize keep the request, so that restart files carry it and
  // atom_modify sort changes it between runs as usual.  "sort bins" keeps LAMMPS' sort,
  // with bins of one grain size without a pair style.  atom_modify sort 0 0 turns either off.
  if (atom->sortfreq > 0 && atom->natoms > 0) {
    double bin = atom->userbinsize;
    if (sort_order == SORT_HILBERT && bin > SORT_SENTINEL) bin = std::ldexp(bin, -SORT_SHIFT);
    if (bin == 0.0 && (sort_order == SORT_HILBERT || !force->pair)) {
      double vsum = 0.0, vall = 0.0;
      for (int i = 0; i < nlocal; i++) vsum += volume[i];
      MPI_Allreduce(&vsum, &vall, 1, MPI_DOUBLE, MPI_SUM, world);
      if (vall > 0.0) bin = cbrt(vall / atom->natoms);
    }
    if (sort_order == SORT_BINS) {
      sfc_freq = 0;
      if (atom->userbinsize == 0.0 && !force->pair && bin > 0.0) {
        atom->userbinsize = bin;
        if (comm->me == 0)
          utils::logmesg(lmp, "atom_style grain: atoms sorted every {} steps in bins of one mean "
                         "grain size ({:.4g}); atom_modify sort sets others\n", atom->sortfreq,
                         bin);
      }
    } else if (bin > 0.0) {
      if (comm->me == 0 && (sfc_freq != atom->sortfreq || sfc_bin != bin))
        utils::logmesg(lmp, "atom_style grain: atoms sorted along a Hilbert curve every {} steps "
                       "in cells of {:.4g}; atom_modify sort sets others\n", atom->sortfreq, bin);
      sfc_freq = atom->sortfreq;
      sfc_bin = bin;
      sfc_next = 0;
      atom->userbinsize = std::ldexp(bin, SORT_SHIFT);
    }
  } else {
    sfc_freq = 0;
  }
  if (sfc_freq > 0 && atom->firstgroupname)
    error->all(FLERR, "atom_modify first cannot be used with the sort of atom_style grain; "
               "turn the sort off with atom_modify sort 0 0");

  // the sort runs in the pre_exchange of fix LDEM_SORT, which must come after every other
  // fix's (see fix_grain_sort.h): it is (re-)created as the last fix.  This is the init of
  // the atom style, before Modify::init builds its lists of fixes; deleting and adding a
  // fix here is what unfix and fix do between runs.
  int isort = modify->find_fix(SORT_FIX_ID);
  if (sfc_freq > 0) {
    if (isort >= 0 && isort != modify->nfix - 1) {
      modify->delete_fix(isort);
      isort = -1;
    }
    if (isort < 0) modify->add_fix(std::string(SORT_FIX_ID) + " all GRAIN/SORT");
  } else if (isort >= 0) {
    modify->delete_fix(isort);
  }

  // exchange buffer must hold the largest grain, with the bond records that the
  // bond style keeps per bond slot in a fix property/atom (which sets no size of its own)
  maxexchange = 64 + 2 * atom->bond_per_atom + atom->maxspecial + max_shape_size() +
      atom->bond_per_atom * LDEM::REC_SIZE;
}

/* ----------------------------------------------------------------------
   order the local grains along a Hilbert curve, every sfc_freq steps
   (force: at a run's setup).  Called before comm->exchange(), so some grains
   may lie just outside the sub-domain: the curve spans the bounding box of
   the local grains.  Ties (grains in one cell) keep their present order.
   The permutation is applied in place as LAMMPS' Atom::sort does, through
   AtomVec::copy(), which also moves the per-atom data of every fix.
------------------------------------------------------------------------- */

void AtomVecGrain::sort_local(int force)
{
  if (sfc_freq <= 0) return;
  const bigint step = update->ntimestep;
  if (!force && step < sfc_next) return;
  sfc_next = (step / sfc_freq) * sfc_freq + sfc_freq;

  const int nlocal = atom->nlocal;
  if (nlocal < 2) return;
  double **x = atom->x;

  double lo[3] = {x[0][0], x[0][1], x[0][2]}, hi[3] = {lo[0], lo[1], lo[2]};
  for (int i = 1; i < nlocal; i++)
    for (int d = 0; d < 3; d++) {
      lo[d] = std::min(lo[d], x[i][d]);
      hi[d] = std::max(hi[d], x[i][d]);
    }
  // cells of sfc_bin, coarser if the box would need more than 2^21 per side
  double inv = 1.0 / sfc_bin;
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double maxcell = double(1u << LDEM::HILBERT_MAX_BITS) - 1.0;
  if (extent * inv > maxcell) inv = maxcell / extent;
  const uint32_t ncell = static_cast<uint32_t>(extent * inv) + 1;
  int bits = 0;
  while ((uint64_t(1) << bits) < ncell) bits++;

  sfc_keys.resize(nlocal);
  for (int i = 0; i < nlocal; i++) {
    uint32_t c[3];
    for (int d = 0; d < 3; d++) {
      const double s = (x[i][d] - lo[d]) * inv;
      c[d] = s <= 0.0 ? 0u : std::min(static_cast<uint32_t>(s), ncell - 1);
    }
    sfc_keys[i] = {LDEM::hilbert_key(c[0], c[1], c[2], bits), i};
  }
  std::sort(sfc_keys.begin(), sfc_keys.end());

  // permute[I] = J: the I-th atom of the new order is the J-th of the old one;
  // current[I] = J: the I-th atom now is the J-th old one
  sfc_permute.resize(nlocal);
  sfc_current.resize(nlocal);
  bool sorted = true;
  for (int i = 0; i < nlocal; i++) {
    sfc_permute[i] = sfc_keys[i].second;
    sfc_current[i] = i;
    if (sfc_permute[i] != i) sorted = false;
  }
  if (sorted) return;

  // One spare slot for the cycles of the permutation, after the ghosts: unlike LAMMPS'
  // sort (after the exchange, when there are no ghosts) this one runs while the ghosts of
  // the last step are still stored, and comm->exchange() clears the atom map through their
  // tags; a ghost overwritten in slot nlocal would leave a stale map entry behind.
  const int spare = nlocal + atom->nghost;
  if (spare >= atom->nmax) grow(0);
  for (int i = 0; i < nlocal; i++) {
    if (sfc_current[i] == sfc_permute[i]) continue;
    copy(i, spare, 0);
    int empty = i;
    while (sfc_permute[empty] != i) {
      copy(sfc_permute[empty], empty, 0);
      empty = sfc_current[empty] = sfc_permute[empty];
    }
    copy(spare, empty, 0);
    sfc_current[empty] = sfc_permute[empty];
  }
  // The map points to the old slots until the next exchange and borders; anything that
  // looks up a tag in between (Comm::setup asks the bond style for its longest bond at
  // every run's setup, right after this sort) must find the new ones. The ghosts are
  // untouched, so they are mapped again as they were, behind the local atoms.
  if (atom->map_style != Atom::MAP_NONE) atom->map_set();
}

/* ----------------------------------------------------------------------
   empty string if the polyhedron of local grain i is usable, else why not
------------------------------------------------------------------------- */

std::string AtomVecGrain::check_shape(int i) const
{
  const Shape &s = shape[i];
  const auto &poly = s.poly;
  if (poly.verts.size() < 4 || poly.faces.size() < 4)
    return fmt::format("it has {} vertices and {} faces (a polyhedron needs at least 4 of each)",
                       poly.verts.size(), poly.faces.size());
  for (std::size_t k = 0; k < poly.verts.size(); k++)
    if (!std::isfinite(poly.verts[k][0]) || !std::isfinite(poly.verts[k][1]) ||
        !std::isfinite(poly.verts[k][2]))
      return fmt::format("vertex {} is missing from the Vertices section or not finite", k);
  double area = 0.0;
  for (std::size_t f = 0; f < poly.faces.size(); f++) {
    if (poly.faces[f].v.size() < 3)
      return fmt::format("face {} is missing from the Faces section", f);
    const LDEM::FacetProperties fp = poly.facet(f);
    if (!(fp.area > 0.0)) return fmt::format("face {} has zero area (degenerate face)", f);
    if (poly.faces[f].tag > 0 && !(s.h[f] > 0.0))
      return fmt::format("face {} has a non-positive nucleus distance h = {}", f, s.h[f]);
    area += fp.area;
  }
  const LDEM::Vec3 closure = poly.area_vector_sum();
  if (closure.norm() > 1e-8 * area) {
    // an edge that only one face uses is the rim of a hole: a face left out (the Faces
    // count of the header one short drops the last face of the last grain) rather than
    // a face turned the wrong way round
    std::map<std::pair<int, int>, int> edges;
    for (const auto &face : poly.faces)
      for (std::size_t k = 0; k < face.v.size(); k++) {
        const int a = face.v[k], b = face.v[(k + 1) % face.v.size()];
        edges[{std::min(a, b), std::max(a, b)}]++;
      }
    int open = 0;
    for (const auto &e : edges) open += e.second == 1;
    if (open >= 3)
      return fmt::format("its faces do not close: {} edges belong to one face only, so a face "
                         "is missing (is the faces count in the header of the data file too "
                         "small, or a line of the Faces section missing?)", open);
    return fmt::format("its faces do not close (|sum A n| = {:.3g} of the surface area); check "
                       "the vertex order of the faces (counter-clockwise seen from outside)",
                       closure.norm() / area);
  }
  const LDEM::MassProperties mp = poly.mass_properties();
  if (!(mp.volume > 0.0)) return fmt::format("its volume {} is not positive", mp.volume);
  if (fabs(mp.volume - volume[i]) > 1e-6 * volume[i])
    return fmt::format("its volume {:.10g} differs from the volume {:.10g} in the Atoms section",
                       mp.volume, volume[i]);
  const double size = cbrt(mp.volume);
  if (mp.centroid.norm() > 1e-6 * size)
    return fmt::format("its centroid lies {:.3g} grain sizes from the atom position (the Atoms "
                       "section must give the centroid)", mp.centroid.norm() / size);

  // convex: every vertex on the inner side of every face plane (a face that is not
  // planar has vertices on both sides of its own plane and fails too)
  for (std::size_t f = 0; f < poly.faces.size(); f++) {
    const LDEM::FacetProperties fp = poly.facet(f);
    for (std::size_t k = 0; k < poly.verts.size(); k++) {
      const double d = fp.normal.dot(poly.verts[k] - fp.centroid);
      if (d > 1e-8 * size)
        return fmt::format("it is not convex: vertex {} lies {:.3g} grain sizes outside the plane "
                           "of face {} (a non-convex, non-planar or self-intersecting polyhedron)",
                           k, d / size, f);
    }
    if (!(s.h[f] < 100.0 * size))
      return fmt::format("face {} has a nucleus distance h = {} of {:.3g} grain sizes (it is the "
                         "distance between two neighbouring Voronoi nuclei, about one grain size)",
                         f, s.h[f], s.h[f] / size);
  }

  // the rigid-body data of the Atoms and Grains sections belong to this polyhedron: in the
  // body frame (the principal frame) its inertia, scaled by the mass, is diag(I1, I2, I3)
  const LDEM::Mat3 J = (rmass[i] / mp.volume) * mp.inertia;
  const double Imax = std::max(inertia[i][0], std::max(inertia[i][1], inertia[i][2]));
  double off = std::max(fabs(J(0, 1)), std::max(fabs(J(0, 2)), fabs(J(1, 2))));
  if (off > 1e-6 * Imax)
    return fmt::format("in its body frame its inertia tensor has off-diagonal terms of {:.3g} of "
                       "its largest moment: the quaternion of the Grains section does not turn "
                       "the grain's principal axes onto the body frame", off / Imax);
  for (int k = 0; k < 3; k++)
    if (fabs(J(k, k) - inertia[i][k]) > 1e-6 * Imax)
      return fmt::format("its principal moments from the polyhedron and the mass {:.6g} are "
                         "{:.6g} {:.6g} {:.6g}, the Grains section gives {:.6g} {:.6g} {:.6g}; "
                         "check the mass (Atoms section) and the moments", rmass[i], J(0, 0),
                         J(1, 1), J(2, 2), inertia[i][0], inertia[i][1], inertia[i][2]);
  // the contact radius: the data file gives the largest sphere about the centroid inside
  // the grain; other radii are a modelling choice (set diameter), but one beyond twice the
  // farthest vertex belongs to some other grain (a unit or column mistake)
  const double rmax = poly.max_distance(LDEM::Vec3::Zero());
  if (radius[i] > 2.0 * rmax)
    return fmt::format("its contact radius {:.6g} (Atoms section, or set diameter) exceeds twice "
                       "the distance {:.6g} of its farthest vertex from the centroid", radius[i],
                       rmax);
  return "";
}

/* ---------------------------------------------------------------------- */

int AtomVecGrain::max_shape_size()
{
  int mine = 0, all;
  for (int i = 0; i < atom->nlocal; i++) mine = MAX(mine, encoded_size(shape[i]));
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
  return all;
}

/* ---------------------------------------------------------------------- */

void AtomVecGrain::omega_from_angmom(int i)
{
  // omega = R I^-1 R^T L  (R: body -> lab)
  const LDEM::Mat3 R = LDEM::quat_to_rotation(quat[i]);
  const LDEM::Vec3 L(angmom[i][0], angmom[i][1], angmom[i][2]);
  LDEM::Vec3 wb = R.transpose() * L;
  for (int k = 0; k < 3; k++) wb[k] = inertia[i][k] > 0.0 ? wb[k] / inertia[i][k] : 0.0;
  const LDEM::Vec3 w = R * wb;
  for (int k = 0; k < 3; k++) omega[i][k] = w[k];
}

void AtomVecGrain::axis_lab(int i, double a[3]) const
{
  const LDEM::Mat3 R = LDEM::quat_to_rotation(quat[i]);
  const LDEM::Vec3 al = R * LDEM::Vec3(axis[i][0], axis[i][1], axis[i][2]);
  for (int k = 0; k < 3; k++) a[k] = al[k];
}

/* ---------------------------------------------------------------------- */

void AtomVecGrain::grow(int n)
{
  AtomVec::grow(n);
  if ((int) shape.size() < atom->nmax) shape.resize(atom->nmax);
}

void AtomVecGrain::grow_pointers()
{
  radius = atom->radius;
  rmass = atom->rmass;
  omega = atom->omega;
  angmom = atom->angmom;
  quat = atom->quat;
  num_bond = atom->num_bond;
  bond_type = atom->bond_type;
  nspecial = atom->nspecial;
}

void AtomVecGrain::copy_bonus(int i, int j, int /*delflag*/)
{
  shape[j] = shape[i];
}

void AtomVecGrain::clear_bonus()
{
  for (std::size_t i = atom->nlocal; i < shape.size(); i++) shape[i] = Shape();
}

/* ----------------------------------------------------------------------
   shape encoding: [n, polyhedron encoding..., h per face]
------------------------------------------------------------------------- */

int AtomVecGrain::encoded_size(const Shape &s)
{
  return 1 + s.poly.encoded_size() + (int) s.h.size();
}

int AtomVecGrain::pack_shape(const Shape &s, double *buf)
{
  std::vector<double> tmp;
  s.poly.encode(tmp);
  int m = 0;
  buf[m++] = tmp.size();
  for (double v : tmp) buf[m++] = v;
  for (double v : s.h) buf[m++] = v;
  return m;
}

int AtomVecGrain::unpack_shape(Shape &s, const double *buf)
{
  // -1 if the encoding is damaged (a truncated or corrupt restart file)
  if (!(buf[0] >= 2.0 && buf[0] < 1e8) || buf[0] != floor(buf[0])) return -1;
  const int n = (int) buf[0];
  if (!s.poly.decode(&buf[1], n)) return -1;
  const int nf = s.poly.faces.size();
  for (int f = 0; f < nf; f++)
    if (!std::isfinite(buf[1 + n + f])) return -1;
  s.h.assign(&buf[1 + n], &buf[1 + n + nf]);
  return 1 + n + nf;
}

int AtomVecGrain::pack_exchange_bonus(int i, double *buf)
{
  return pack_shape(shape[i], buf);
}

int AtomVecGrain::unpack_exchange_bonus(int ilocal, double *buf)
{
  if ((int) shape.size() <= ilocal) shape.resize(atom->nmax);
  const int m = unpack_shape(shape[ilocal], buf);
  if (m < 0)
    error->one(FLERR, "atom_style grain: the polyhedron of grain {} arrived damaged from another "
               "rank (exchange buffer overrun?)", atom->tag[ilocal]);
  return m;
}

int AtomVecGrain::size_restart_bonus()
{
  int n = 0;
  for (int i = 0; i < atom->nlocal; i++) n += encoded_size(shape[i]);
  return n;
}

int AtomVecGrain::pack_restart_bonus(int i, double *buf)
{
  return pack_shape(shape[i], buf);
}

/* ----------------------------------------------------------------------
   one grain's record of a restart file, checked before AtomVec::unpack_restart
   writes it into the per-atom arrays: LAMMPS' generic reader trusts the counts
   in the record (the number of bonds sizes a loop that writes bond_type[i][k],
   the record size one that writes atom->extra[i][k]), so a corrupt file would
   write past those arrays, and a coordinate of 1e300 would make Domain::remap()
   loop for ever.  Layout (fields_restart): size, x[3], tag, type, mask, image,
   v[3], num_bond, bond_type[nb], bond_atom[nb], radius, rmass, omega[3],
   angmom[3], quat[4], inertia[3], volume, axis[3], polyhedron, fix extras.
------------------------------------------------------------------------- */

int AtomVecGrain::unpack_restart(double *buf)
{
  auto damaged = [&](const std::string &what) {
    error->one(FLERR, "read_restart: a grain record of the restart file is damaged: {} "
               "(truncated or corrupt restart file)", what);
  };
  auto finite = [&](int from, int n, const char *name) {
    for (int k = from; k < from + n; k++)
      if (!std::isfinite(buf[k])) damaged(fmt::format("its {} is {}", name, buf[k]));
  };
  const double size = buf[0];
  if (!(size >= 32.0 && size < 1e8) || size != floor(size))
    damaged(fmt::format("its length is {}", size));
  finite(1, 3, "position");
  const tagint id = (tagint) ubuf(buf[4]).i;
  if (id <= 0 || id > MAXTAGINT) damaged(fmt::format("its atom ID is {}", id));
  const int itype = (int) ubuf(buf[5]).i;
  if (itype < 1 || itype > atom->ntypes)
    damaged(fmt::format("grain {} has atom type {} of {}", id, itype, atom->ntypes));
  // a coordinate far outside the box (shrink-wrapped boxes hold every grain; periodic
  // images lie within a skin of the box) would hang the remap into the box
  for (int d = 0; d < 3; d++) {
    const double prd = domain->boxhi[d] - domain->boxlo[d];
    if (!(buf[1 + d] > domain->boxlo[d] - 10.0 * prd && buf[1 + d] < domain->boxhi[d] + 10.0 * prd))
      damaged(fmt::format("grain {} lies at {} along axis {}, far outside the box [{}, {}]", id,
                          buf[1 + d], d, domain->boxlo[d], domain->boxhi[d]));
  }
  finite(8, 3, "velocity");
  const bigint nb = (bigint) ubuf(buf[11]).i;
  if (nb < 0 || nb > atom->bond_per_atom)
    damaged(fmt::format("grain {} has {} bonds, the most a grain has in this file is {}", id, nb,
                        atom->bond_per_atom));
  for (int k = 0; k < nb; k++) {
    const int t = (int) ubuf(buf[12 + k]).i;
    const tagint j = (tagint) ubuf(buf[12 + nb + k]).i;
    if (t < 1 || t > atom->nbondtypes || j <= 0 || j > MAXTAGINT)
      damaged(fmt::format("bond {} of grain {} has type {} and partner {}", k, id, t, j));
  }
  const int m = 12 + 2 * (int) nb;
  finite(m, 19, "radius, mass, omega, angular momentum, quaternion, inertia, volume or axis");
  if (!(buf[m] > 0.0 && buf[m + 1] > 0.0 && buf[m + 12] > 0.0 && buf[m + 13] > 0.0 &&
        buf[m + 14] > 0.0 && buf[m + 15] > 0.0))
    damaged(fmt::format("grain {} has a non-positive radius, mass, moment or volume", id));
  const double qn = buf[m + 8] * buf[m + 8] + buf[m + 9] * buf[m + 9] +
      buf[m + 10] * buf[m + 10] + buf[m + 11] * buf[m + 11];
  if (!(fabs(qn - 1.0) < 1e-6)) damaged(fmt::format("grain {} has a quaternion of norm {}", id, sqrt(qn)));
  // the polyhedron, then the fixes' per-atom values: at most the columns atom->extra has
  const int ms = m + 19;
  const double nshape = buf[ms];
  if (!(nshape >= 2.0 && ms + 1 + nshape <= size))
    damaged(fmt::format("the polyhedron of grain {} claims {} values of a record of {}", id,
                        nshape, size));
  Shape probe;
  const int mshape = unpack_shape(probe, &buf[ms]);
  if (mshape < 0 || ms + mshape > size)
    damaged(fmt::format("the polyhedron of grain {} does not decode", id));
  const double nextra = size - (ms + mshape);
  if (nextra > atom->nextra_store)
    damaged(fmt::format("grain {} carries {} values for fixes, the file has room for {}", id,
                        nextra, atom->nextra_store));
  return AtomVec::unpack_restart(buf);
}

int AtomVecGrain::unpack_restart_bonus(int ilocal, double *buf)
{
  if ((int) shape.size() <= ilocal) shape.resize(atom->nmax);
  const int m = unpack_shape(shape[ilocal], buf);
  if (m < 0)
    error->one(FLERR, "atom_style grain: the polyhedron of grain {} in the restart file is "
               "damaged (truncated or corrupt restart file)", atom->tag[ilocal]);
  return m;
}

/* ---------------------------------------------------------------------- */

void AtomVecGrain::create_atom_post(int ilocal)
{
  // a grain made by create_atoms has no polyhedron: init() stops the run
  radius[ilocal] = 0.5;
  rmass[ilocal] = 1.0;
  volume[ilocal] = 1.0;
  quat[ilocal][0] = 1.0;
  quat[ilocal][1] = quat[ilocal][2] = quat[ilocal][3] = 0.0;
  axis[ilocal][0] = axis[ilocal][1] = 0.0;
  axis[ilocal][2] = 1.0;
  shape[ilocal] = Shape();
}

/* ----------------------------------------------------------------------
   broken bonds carry a negative type; restart files store them positive
   (as atom_style bpm/sphere does)
------------------------------------------------------------------------- */

void AtomVecGrain::pack_restart_pre(int ilocal)
{
  if (bond_per_atom < atom->bond_per_atom) {
    delete[] bond_negative;
    bond_per_atom = atom->bond_per_atom;
    bond_negative = new int[bond_per_atom];
  }
  any_bond_negative = 0;
  for (int m = 0; m < num_bond[ilocal]; m++) {
    if (bond_type[ilocal][m] < 0) {
      bond_negative[m] = 1;
      bond_type[ilocal][m] = -bond_type[ilocal][m];
      any_bond_negative = 1;
    } else
      bond_negative[m] = 0;
  }
}

void AtomVecGrain::pack_restart_post(int ilocal)
{
  if (any_bond_negative)
    for (int m = 0; m < num_bond[ilocal]; m++)
      if (bond_negative[m]) bond_type[ilocal][m] = -bond_type[ilocal][m];
}

void AtomVecGrain::unpack_restart_init(int ilocal)
{
  nspecial[ilocal][0] = nspecial[ilocal][1] = nspecial[ilocal][2] = 0;
}

/* ----------------------------------------------------------------------
   check what AtomVec::data_atom() read; orientation, inertia and the
   polyhedron follow in the Grains, Vertices and Faces sections
------------------------------------------------------------------------- */

void AtomVecGrain::data_atom_post(int ilocal)
{
  const tagint id = atom->tag[ilocal];
  if (!(volume[ilocal] > 0.0) || !std::isfinite(volume[ilocal]))
    error->one(FLERR, "Invalid volume {} of grain {} in the Atoms section of the data file "
               "(must be positive)", volume[ilocal], id);
  if (!(rmass[ilocal] > 0.0) || !std::isfinite(rmass[ilocal]))
    error->one(FLERR, "Invalid mass {} of grain {} in the Atoms section of the data file "
               "(must be positive)", rmass[ilocal], id);
  if (!(radius[ilocal] > 0.0) || !std::isfinite(radius[ilocal]))
    error->one(FLERR, "Invalid contact radius {} of grain {} in the Atoms section of the data "
               "file (must be positive)", radius[ilocal], id);

  num_bond[ilocal] = 0;
  nspecial[ilocal][0] = nspecial[ilocal][1] = nspecial[ilocal][2] = 0;
  quat[ilocal][0] = 1.0;
  quat[ilocal][1] = quat[ilocal][2] = quat[ilocal][3] = 0.0;
  inertia[ilocal][0] = inertia[ilocal][1] = inertia[ilocal][2] = 0.0;
  axis[ilocal][0] = axis[ilocal][1] = 0.0;
  axis[ilocal][2] = 1.0;
  omega[ilocal][0] = omega[ilocal][1] = omega[ilocal][2] = 0.0;
  angmom[ilocal][0] = angmom[ilocal][1] = angmom[ilocal][2] = 0.0;
  shape[ilocal] = Shape();
}

/* ----------------------------------------------------------------------
   Velocities line: id vx vy vz lx ly lz (angular momentum, lab frame);
   omega follows from it once the Grains section gave I and the orientation
------------------------------------------------------------------------- */

void AtomVecGrain::data_vel(int ilocal, const std::vector<std::string> &values)
{
  AtomVec::data_vel(ilocal, values);
  omega_from_angmom(ilocal);
}

/* ----------------------------------------------------------------------
   per-grain values for compute property/atom
------------------------------------------------------------------------- */

int AtomVecGrain::property_atom(const std::string &name)
{
  static const char *names[] = {"volume", "inertia1", "inertia2", "inertia3",
                                "axisx", "axisy", "axisz", "nfaces", "nvertices"};
  for (int k = 0; k < 9; k++)
    if (name == names[k]) return k;
  return -1;
}

void AtomVecGrain::pack_property_atom(int index, double *buf, int nvalues, int groupbit)
{
  int *mask = atom->mask;
  int nlocal = atom->nlocal;
  for (int i = 0, n = 0; i < nlocal; i++, n += nvalues) {
    if (!(mask[i] & groupbit)) {
      buf[n] = 0.0;
      continue;
    }
    double a[3];
    switch (index) {
      case 0: buf[n] = volume[i]; break;
      case 1: case 2: case 3: buf[n] = inertia[i][index - 1]; break;
      case 4: case 5: case 6: axis_lab(i, a); buf[n] = a[index - 4]; break;
      case 7: buf[n] = shape[i].poly.faces.size(); break;
      case 8: buf[n] = shape[i].poly.verts.size(); break;
      default: buf[n] = 0.0;
    }
  }
}

/* ---------------------------------------------------------------------- */

double AtomVecGrain::memory_usage_bonus()
{
  double bytes = 0.0;
  for (int i = 0; i < atom->nlocal; i++) bytes += sizeof(double) * encoded_size(shape[i]);
  return bytes;
}
