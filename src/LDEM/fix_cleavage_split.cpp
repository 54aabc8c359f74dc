/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix cleavage-split (see fix_cleavage_split.h, doc/fix_cleavage_split.rst)
------------------------------------------------------------------------- */

#include "fix_cleavage_split.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "compute_grain_stress.h"
#include "domain.h"
#include "error.h"
#include "fix_bond_history.h"
#include "fix_grain_timestep.h"
#include "fix_store_local.h"
#include "group.h"
#include "force.h"
#include "math_const.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "platform.h"
#include "update.h"

#include "ldem_fracture.h"
#include "ldem_record.h"
#include "ldem_split.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace LDEM;

namespace {
// per-grain values of this fix
enum { PA_GENERATION = 0, PA_REFUSED = 1, NPERATOM = 2 };
// global counters (compute_vector, 1-based in the input)
enum {
  C_TENSION = 0,
  C_SHEAR = 1,
  C_REFUSED_SIZE = 2,
  C_REFUSED_GENERATION = 3,
  C_DEFERRED = 4,
  C_CANDIDATES = 5,
  C_CHECKED = 6,
  C_DT = 7,
  C_TCHECK = 8,
  C_TSPLIT = 9
};
// split modes (the same values as the bond states of the cleavage contact)
enum { SPLIT_TENSION = BOND_BROKEN_TENSION, SPLIT_SHEAR = BOND_BROKEN_SHEAR };

// split descriptor, the message every rank gets for every split
enum {
  D_P = 0,         // parent ID
  D_MODE = 1,      // tension or shear
  D_STRESS = 2,    // grain stress at the check (lab; xx yy zz xy xz yz)
  D_A = 8,         // cleavage normal, parent body frame
  D_C0 = 11,       // child 0 centroid (parent frame)
  D_AX0 = 14,      // child 0 principal axes (columns, row-major 3x3)
  D_C1 = 23,
  D_AX1 = 26,
  D_NCUT = 35,     // number of cut facets
  D_HEAD = 36,
  // per cut facet: neighbour ID, then per part: area fraction, centroid offset (3), S (9)
  CUT_PART = 13,
  CUT_SIZE = 1 + 2 * CUT_PART
};

// a cut facet's part smaller than this fraction is left to the other child
constexpr double MIN_PART = 1e-6;

struct Split {
  const double *d = nullptr;
  tagint P = 0, T2 = 0;
  double Q[2][9], o[2][3], rq[2][4];    // per child: frame change of the parent's records
  std::unordered_map<tagint, const double *> cut;    // neighbour ID -> its cut entry
  int child_of_arm(const double *arm) const { return rbsn::dot(d + D_A, arm) > 0.0 ? 1 : 0; }
};

// every rank's doubles, in rank order, on every rank
std::vector<double> allgather(const std::vector<double> &mine, int nprocs, MPI_Comm world)
{
  const int n = mine.size();
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int ntot = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = ntot;
    ntot += counts[p];
  }
  std::vector<double> all(ntot);
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                 MPI_DOUBLE, world);
  return all;
}

}    // namespace

/* ----------------------------------------------------------------------
   fix ID group cleavage-split sigma_t c phi keyword value ...
     every N            check every N steps (default 50)
     bondtype T         bond type of the cleavage contact (default 1; must be breakable)
     kc K               its normal stiffness (default: that type's kc; kt scales with it)
     min/volume V       smallest child volume (default 0)
     max/aspect R       largest child aspect ratio, circumscribed / inscribed radius about
                        its centroid (default 10)
     generations G      largest number of splits in a grain's ancestry (default 3)
     timestep F         after splits, lower the time step to F x the estimate of compute
                        grain/timestep contacts all, if it is larger (default: off)
     store/local ID N   split events to a fix STORE/LOCAL for dump local
------------------------------------------------------------------------- */

FixCleavageSplit::FixCleavageSplit(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), sigma_t(0.0), cohesion(0.0), tanphi(0.0), btype(1), kc_cap(-1.0),
    min_volume(0.0), max_aspect(10.0), max_generation(3), dt_factor(0.0), peratom(nullptr),
    npending_all(0), dt_check(0), maxshape_init(0), id_stress(nullptr), id_dt(nullptr),
    cstress(nullptr), cdt(nullptr), avec(nullptr), bond(nullptr), fix_store_local(nullptr),
    id_fix_store_local(nullptr), store_local_freq(0)
{
  if (narg < 6) utils::missing_cmd_args(FLERR, "fix cleavage-split (sigma_t c phi)", error);
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Fix cleavage-split requires atom_style grain");

  sigma_t = utils::numeric(FLERR, arg[3], false, lmp);
  cohesion = utils::numeric(FLERR, arg[4], false, lmp);
  const double phi = utils::numeric(FLERR, arg[5], false, lmp);
  if (!(sigma_t > 0.0) || !std::isfinite(sigma_t) || !(cohesion > 0.0) || !std::isfinite(cohesion))
    error->all(FLERR, "Fix cleavage-split: the cleavage tensile strength sigma_t = {} and "
               "cohesion c = {} must be positive", sigma_t, cohesion);
  if (!(phi >= 0.0 && phi < 90.0))
    error->all(FLERR, "Fix cleavage-split: the cleavage friction angle phi = {} must be in "
               "[0, 90) degrees", phi);
  tanphi = tan(phi * MathConst::MY_PI / 180.0);

  nevery = 50;
  int iarg = 6;
  auto need = [&](const char *kw, int n) {
    if (iarg + n > narg) utils::missing_cmd_args(FLERR, std::string("fix cleavage-split ") + kw, error);
  };
  while (iarg < narg) {
    const char *kw = arg[iarg];
    if (strcmp(kw, "every") == 0) {
      need(kw, 2);
      nevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (nevery <= 0) error->all(FLERR, "Fix cleavage-split every must be positive");
      iarg += 2;
    } else if (strcmp(kw, "bondtype") == 0) {
      need(kw, 2);
      btype = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (btype < 1 || btype > atom->nbondtypes)
        error->all(FLERR, "Fix cleavage-split bondtype {} is not a bond type (1 to {})", btype,
                   atom->nbondtypes);
      iarg += 2;
    } else if (strcmp(kw, "kc") == 0) {
      need(kw, 2);
      kc_cap = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(kc_cap > 0.0) || !std::isfinite(kc_cap))
        error->all(FLERR, "Fix cleavage-split kc must be positive");
      iarg += 2;
    } else if (strcmp(kw, "min/volume") == 0) {
      need(kw, 2);
      min_volume = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(min_volume >= 0.0)) error->all(FLERR, "Fix cleavage-split min/volume must be >= 0");
      iarg += 2;
    } else if (strcmp(kw, "max/aspect") == 0) {
      need(kw, 2);
      max_aspect = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(max_aspect > 1.0)) error->all(FLERR, "Fix cleavage-split max/aspect must be > 1");
      iarg += 2;
    } else if (strcmp(kw, "generations") == 0) {
      need(kw, 2);
      max_generation = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (max_generation < 1) error->all(FLERR, "Fix cleavage-split generations must be >= 1");
      iarg += 2;
    } else if (strcmp(kw, "timestep") == 0) {
      need(kw, 2);
      dt_factor = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(dt_factor > 0.0 && dt_factor <= 1.0))
        error->all(FLERR, "Fix cleavage-split timestep factor must be in (0, 1]");
      iarg += 2;
    } else if (strcmp(kw, "store/local") == 0) {
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "fix cleavage-split store/local", error);
      delete[] id_fix_store_local;
      id_fix_store_local = utils::strdup(arg[iarg + 1]);
      store_local_freq = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (store_local_freq <= 0)
        error->all(FLERR, "Fix cleavage-split store/local: N must be positive");
      iarg += 3;
    } else
      error->all(FLERR,
                 "Unknown fix cleavage-split keyword {} (known: every bondtype kc min/volume "
                 "max/aspect generations timestep store/local)", kw);
  }

  vector_flag = 1;
  size_vector = NCOUNT;
  extvector = 0;
  global_freq = 1;
  peratom_flag = 1;
  size_peratom_cols = NPERATOM;
  peratom_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  force_reneighbor = 1;
  next_reneighbor = -1;
  maxexchange_dynamic = 1;
  maxexchange = NPERATOM + 1;
  for (double &c : count) c = 0.0;

  FixCleavageSplit::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) FixCleavageSplit::set_arrays(i);

  // the grain stress and the cleavage criterion: compute grain-stress
  id_stress = utils::strdup(std::string(id) + "_stress");
  modify->add_compute(fmt::format("{} {} grain-stress cleavage {:.17g} {:.17g} {:.17g}", id_stress,
                                  group->names[igroup], sigma_t, cohesion, phi));
  if (dt_factor > 0.0) {
    id_dt = utils::strdup(std::string(id) + "_dt");
    modify->add_compute(fmt::format("{} all grain/timestep contacts all", id_dt));
  }
}

/* ----------------------------------------------------------------------
   the fix STORE/LOCAL for split events (a fix cannot be added while this
   one is being added, hence here)
------------------------------------------------------------------------- */

void FixCleavageSplit::post_constructor()
{
  if (id_fix_store_local) {
    auto ifix = modify->get_fix_by_id(id_fix_store_local);
    if (!ifix)
      ifix = modify->add_fix(
          fmt::format("{} all STORE/LOCAL {} 9", id_fix_store_local, store_local_freq));
    fix_store_local = dynamic_cast<FixStoreLocal *>(ifix);
    if (!fix_store_local)
      error->all(FLERR, "Fix cleavage-split store/local: fix {} exists and is not a STORE/LOCAL "
                 "fix", id_fix_store_local);
  }
}

/* ---------------------------------------------------------------------- */

FixCleavageSplit::~FixCleavageSplit()
{
  if (modify->nfix) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  if (id_stress && modify->ncompute && modify->get_compute_by_id(id_stress))
    modify->delete_compute(id_stress);
  if (id_dt && modify->ncompute && modify->get_compute_by_id(id_dt)) modify->delete_compute(id_dt);
  delete[] id_stress;
  delete[] id_dt;
  delete[] id_fix_store_local;
  memory->destroy(peratom);
}

int FixCleavageSplit::setmask()
{
  return PRE_EXCHANGE | END_OF_STEP | POST_RUN;
}

/* ---------------------------------------------------------------------- */

void FixCleavageSplit::init()
{
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Fix cleavage-split requires bond_style rbsn/aniso");
  if (!bond->breakable[btype])
    error->all(FLERR,
               "Fix cleavage-split: bond type {} carries the contact of a split grain's cleavage "
               "facet and must be breakable (bond_coeff {} ... kc K phi_r PHI), or choose "
               "another type with 'bondtype'", btype, btype);
  if (kc_cap < 0.0) kc_cap = bond->contact[btype].kc;
  if (force->special_lj[2] != 1.0 || force->special_lj[3] != 1.0 ||
      force->special_coul[2] != 1.0 || force->special_coul[3] != 1.0)
    error->all(FLERR, "Fix cleavage-split keeps the 1-2 special lists of split grains and "
               "needs 1-3 and 1-4 weights of 1 (for example special_bonds lj 0 1 1 coul 0 1 1)");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "Fix cleavage-split requires an atom map (atom_modify map array or hash)");
  for (const auto &f : modify->get_fix_by_style("^cleavage-split$"))
    if (f != this)
      error->all(FLERR, "Fix cleavage-split: fix {} is a second cleavage-split fix; grains may "
                 "only be split by one (use one fix with a group that holds them all)", f->id);
  cstress = dynamic_cast<ComputeGrainStress *>(modify->get_compute_by_id(id_stress));
  if (!cstress) error->all(FLERR, "Fix cleavage-split: its compute {} is missing", id_stress);
  if (id_dt) {
    cdt = modify->get_compute_by_id(id_dt);
    if (!cdt) error->all(FLERR, "Fix cleavage-split: its compute {} is missing", id_dt);
  }
  if (!maxshape_init) maxshape_init = avec->max_shape_size();
}

/* ----------------------------------------------------------------------
   check every N steps: the grains that fail on their cleavage plane
------------------------------------------------------------------------- */

void FixCleavageSplit::end_of_step()
{
  if (dt_check) reset_timestep();
  if (update->ntimestep % nevery) return;
  // a grain that fails now splits at the next step, which this run does not have:
  // the next run checks it in its setup, from the same state
  if (update->ntimestep == update->laststep) return;
  check();
}

/* ----------------------------------------------------------------------
   a run that starts on a check step checks in its setup (forces are ready):
   the check the previous run left to this one at its last step.  Nothing is
   pending between runs, so restart and data files hold the whole state.
------------------------------------------------------------------------- */

void FixCleavageSplit::setup(int /*vflag*/)
{
  if (update->ntimestep > 0 && update->ntimestep % nevery == 0 && update->nsteps > 0) check();
}

void FixCleavageSplit::post_run()
{
  pending.clear();
  npending_all = 0;
  next_reneighbor = -1;
}

// the split of local grain i along its cleavage plane
SplitGeometry FixCleavageSplit::geometry(int i) const
{
  const Vec3 a(avec->axis[i][0], avec->axis[i][1], avec->axis[i][2]);
  return split_polyhedron(avec->shape[i].poly, a, 1e-9 * cbrt(avec->volume[i]));
}

void FixCleavageSplit::check()
{
  const double t0 = platform::walltime();
  check_grains();
  count[C_TCHECK] += platform::walltime() - t0;
}

void FixCleavageSplit::check_grains()
{
  cstress->compute_peratom();
  double **out = cstress->array_atom;
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  tagint *tag = atom->tag;

  struct Cand {
    tagint tag;
    double util;
    int i, mode;
  };
  std::vector<Cand> cand;
  double nchecked = 0.0, nref_size = 0.0, nref_gen = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    nchecked += 1.0;
    const double util = out[i][11];
    if (!(util >= 1.0)) continue;
    if (peratom[i][PA_REFUSED] != 0.0) continue;
    if (peratom[i][PA_GENERATION] >= max_generation) {
      peratom[i][PA_REFUSED] = 1.0;
      nref_gen += 1.0;
      continue;
    }
    const SplitGeometry g = geometry(i);
    bool ok = g.ok;
    for (int k = 0; ok && k < 2; k++)
      if (g.child[k].volume < min_volume ||
          g.child[k].circumscribed > max_aspect * g.child[k].inscribed)
        ok = false;
    if (!ok) {
      peratom[i][PA_REFUSED] = 1.0;
      nref_size += 1.0;
      continue;
    }
    cand.push_back({tag[i], util, i, out[i][9] >= sigma_t ? SPLIT_TENSION : SPLIT_SHEAR});
  }

  // every rank learns the candidates (tag, utilization): a grain splits only if no
  // bonded neighbour fails more (one of two touching grains per check)
  double sums[4] = {nchecked, nref_size, nref_gen, (double) cand.size()}, allsums[4];
  MPI_Allreduce(sums, allsums, 4, MPI_DOUBLE, MPI_SUM, world);
  const bigint ntotal = (bigint) allsums[3];
  count[C_CHECKED] = allsums[0];
  count[C_REFUSED_SIZE] += allsums[1];
  count[C_REFUSED_GENERATION] += allsums[2];
  count[C_CANDIDATES] = ntotal;
  if (ntotal == 0) return;

  std::vector<double> mine;
  for (const Cand &c : cand) mine.insert(mine.end(), {(double) c.tag, c.util});
  const std::vector<double> all = allgather(mine, comm->nprocs, world);
  std::unordered_map<tagint, double> util_of;
  for (std::size_t k = 0; k + 1 < all.size(); k += 2) util_of[(tagint) all[k]] = all[k + 1];

  double ndeferred = 0.0;
  int **nspecial = atom->nspecial;
  tagint **special = atom->special;
  for (const Cand &c : cand) {
    bool defer = false;
    for (int s = 0; s < nspecial[c.i][0] && !defer; s++) {
      auto it = util_of.find(special[c.i][s]);
      if (it == util_of.end()) continue;
      if (it->second > c.util || (it->second == c.util && it->first < c.tag)) defer = true;
    }
    if (defer) {
      ndeferred += 1.0;
      continue;
    }
    Pending p;
    p.tag = c.tag;
    p.mode = c.mode;
    for (int k = 0; k < 6; k++) p.stress[k] = out[c.i][k];
    pending.push_back(p);
  }
  double lsum[2] = {ndeferred, (double) pending.size()}, gsum[2];
  MPI_Allreduce(lsum, gsum, 2, MPI_DOUBLE, MPI_SUM, world);
  count[C_DEFERRED] += gsum[0];
  npending_all = (bigint) gsum[1];
  if (npending_all) next_reneighbor = update->ntimestep + 1;
}

/* ----------------------------------------------------------------------
   the splits decided at the last check, before LAMMPS migrates atoms
------------------------------------------------------------------------- */

void FixCleavageSplit::pre_exchange()
{
  if (npending_all && next_reneighbor == update->ntimestep) split_all();
}

/* ---------------------------------------------------------------------- */

void FixCleavageSplit::append_bond(int i, int type, tagint partner, const double *rec)
{
  if (atom->num_bond[i] >= atom->bond_per_atom)
    error->one(FLERR,
               "Fix cleavage-split: grain {} needs more than {} bond slots after a split; "
               "give read_data extra/bond/per/atom (for example extra/bond/per/atom {})",
               atom->tag[i], atom->bond_per_atom, MAX(8, atom->bond_per_atom / 2));
  const int m = atom->num_bond[i]++;
  atom->bond_type[i][m] = type;
  atom->bond_atom[i][m] = partner;
  FixBondHistory *hist = bond->history();
  for (int k = 0; k < REC_SIZE; k++) hist->update_atom_value(i, m, k, rec[k]);
}

void FixCleavageSplit::special_replace(int i, tagint from, tagint to)
{
  tagint *sp = atom->special[i];
  for (int s = 0; s < atom->nspecial[i][0]; s++)
    if (sp[s] == from) sp[s] = to;
}

void FixCleavageSplit::special_add(int i, tagint t)
{
  int *ns = atom->nspecial[i];
  tagint *sp = atom->special[i];
  for (int s = 0; s < ns[0]; s++)
    if (sp[s] == t) return;
  if (ns[2] >= atom->maxspecial)
    error->one(FLERR,
               "Fix cleavage-split: grain {} needs more than {} special neighbours after a "
               "split; give read_data extra/special/per/atom (for example "
               "extra/special/per/atom 8)", atom->tag[i], atom->maxspecial);
  // insert at the end of the 1-2 part
  for (int s = ns[2]; s > ns[0]; s--) sp[s] = sp[s - 1];
  sp[ns[0]] = t;
  ns[0]++;
  ns[1]++;
  ns[2]++;
}

/* ----------------------------------------------------------------------
   perform the pending splits on all ranks
------------------------------------------------------------------------- */

void FixCleavageSplit::split_all()
{
  const double t0 = platform::walltime();
  split_grains();
  count[C_TSPLIT] += platform::walltime() - t0;
}

void FixCleavageSplit::split_grains()
{
  const int ndata = REC_SIZE;
  FixBondHistory *hist = bond->history();
  tagint *tag = atom->tag;
  const int newton = force->newton_bond;

  // 1. descriptors of this rank's splits (their geometry is kept for step 3)
  std::vector<double> mine;
  std::unordered_map<tagint, SplitGeometry> geo;
  for (const Pending &p : pending) {
    const int i = atom->map(p.tag);
    if (i < 0 || i >= atom->nlocal)
      error->one(FLERR, "Fix cleavage-split: grain {} left this rank between its check and its "
                 "split", p.tag);
    const Vec3 a(avec->axis[i][0], avec->axis[i][1], avec->axis[i][2]);
    const auto &shape = avec->shape[i];
    const SplitGeometry &g = geo[p.tag] = geometry(i);
    if (!g.ok) error->one(FLERR, "Fix cleavage-split: the split of grain {} failed", p.tag);
    const std::size_t start = mine.size();
    mine.resize(start + D_HEAD, 0.0);
    double *d = &mine[start];
    d[D_P] = (double) p.tag;
    d[D_MODE] = p.mode;
    for (int k = 0; k < 6; k++) d[D_STRESS + k] = p.stress[k];
    for (int k = 0; k < 3; k++) {
      d[D_A + k] = a[k];
      d[D_C0 + k] = g.child[0].centroid[k];
      d[D_C1 + k] = g.child[1].centroid[k];
    }
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) {
        d[D_AX0 + 3 * r + c] = g.child[0].axes(r, c);
        d[D_AX1 + 3 * r + c] = g.child[1].axes(r, c);
      }
    // cut facets towards neighbours: the parent faces both children inherit
    int ncut = 0;
    for (int f = 0; f < (int) shape.poly.faces.size(); f++) {
      const tagint t = shape.poly.faces[f].tag;
      if (t <= 0) continue;
      int part[2] = {-1, -1};
      for (int k = 0; k < 2; k++)
        for (int q = 0; q < (int) g.child[k].origin.size(); q++)
          if (g.child[k].origin[q] == f) part[k] = q;
      if (part[0] < 0 || part[1] < 0) continue;
      const double A0 = g.child[0].face_parent[part[0]].area;
      const double A1 = g.child[1].face_parent[part[1]].area;
      if (A0 < MIN_PART * (A0 + A1) || A1 < MIN_PART * (A0 + A1)) continue;
      const FacetProperties whole = shape.poly.facet(f);
      const std::size_t at = mine.size();
      mine.resize(at + CUT_SIZE);
      double *e = &mine[at];
      e[0] = (double) t;
      for (int k = 0; k < 2; k++) {
        const FacetProperties &fp = g.child[k].face_parent[part[k]];
        double *pp = e + 1 + k * CUT_PART;
        pp[0] = fp.area / (A0 + A1);
        for (int c = 0; c < 3; c++) pp[1 + c] = fp.centroid[c] - whole.centroid[c];
        const Mat3 S = facet_second_moment(fp);
        for (int r = 0; r < 3; r++)
          for (int c = 0; c < 3; c++) pp[4 + 3 * r + c] = S(r, c);
      }
      ncut++;
    }
    mine[start + D_NCUT] = ncut;
  }

  // 2. every rank gets every descriptor; new IDs follow the parents' order
  const std::vector<double> all = allgather(mine, comm->nprocs, world);
  const int ntot = all.size();
  std::vector<Split> splits;
  for (int pos = 0; pos < ntot;) {
    Split s;
    s.d = &all[pos];
    s.P = (tagint) s.d[D_P];
    const int ncut = (int) s.d[D_NCUT];
    for (int c = 0; c < ncut; c++) {
      const double *e = s.d + D_HEAD + c * CUT_SIZE;
      s.cut[(tagint) e[0]] = e;
    }
    pos += D_HEAD + ncut * CUT_SIZE;
    splits.push_back(std::move(s));
  }
  std::sort(splits.begin(), splits.end(), [](const Split &x, const Split &y) { return x.P < y.P; });
  tagint maxtag = 0, maxtag_all;
  for (int i = 0; i < atom->nlocal; i++) maxtag = MAX(maxtag, tag[i]);
  MPI_Allreduce(&maxtag, &maxtag_all, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  std::unordered_map<tagint, int> split_of;    // parent or new ID -> index in splits
  for (int k = 0; k < (int) splits.size(); k++) {
    Split &s = splits[k];
    s.T2 = maxtag_all + 1 + k;
    split_of[s.P] = k;
    split_of[s.T2] = k;
    for (int c = 0; c < 2; c++) {
      Mat3 ax;
      const double *axd = s.d + (c ? D_AX1 : D_AX0);
      for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++) ax(r, q) = axd[3 * r + q];
      const Vec3 cc(s.d[(c ? D_C1 : D_C0)], s.d[(c ? D_C1 : D_C0) + 1], s.d[(c ? D_C1 : D_C0) + 2]);
      const Mat3 Q = ax.transpose();
      const Vec3 o = -(Q * cc);
      for (int r = 0; r < 3; r++) {
        for (int q = 0; q < 3; q++) s.Q[c][3 * r + q] = Q(r, q);
        s.o[c][r] = o[r];
      }
      rotation_to_quat(ax, s.rq[c]);
    }
  }
  if (maxtag_all + (tagint) splits.size() >= MAXTAGINT)
    error->all(FLERR, "Fix cleavage-split: new atom IDs exceed the largest allowed ID");

  // transform a record of a bond of parent s (at end endP) for child c
  auto to_child = [&](const Split &s, double *rec, int endP, int c) {
    record::change_frame(rec, endP, s.Q[c], s.o[c], s.rq[c]);
    record::drop_weights(rec, endP);
    // the new ID is larger than any other: a partner with a smaller ID than the new
    // grain becomes end A where the parent was A
    if (c == 1 && endP == record::END_A) record::swap_ends(rec);
  };

  // the records of a bond (record r0, partner t) of parent s for its children: out[0] and
  // out[1] for a cut facet, out[c] for the child c that holds the facet; returns the mask
  // of the children it goes to (bit c for child c)
  auto child_records = [&](const Split &s, const double *r0, tagint t, double out[2][REC_SIZE]) {
    const int endP = record::end_of(s.P, t);
    auto cut = s.cut.find(t);
    if (cut != s.cut.end()) {
      for (int c = 0; c < 2; c++) {
        const double *pp = cut->second + 1 + c * CUT_PART;
        record::split_part(r0, endP, pp[0], pp + 1, pp + 4, out[c]);
        to_child(s, out[c], endP, c);
      }
      return 3;
    }
    const int c = s.child_of_arm(r0 + (endP == record::END_A ? REC_ARMA : REC_ARMB));
    for (int k = 0; k < REC_SIZE; k++) out[c][k] = r0[k];
    to_child(s, out[c], endP, c);
    return 1 << c;
  };
  double out[2][REC_SIZE];

  // (P, partner, mask of children it is bonded to) for the special lists
  std::vector<double> links;
  bigint slots_added = 0;
  std::vector<double> rec(ndata);

  // ghosts are rebuilt after this; new grains go to the end of the local atoms
  atom->nghost = 0;

  // 3. the splits of this rank's grains
  std::vector<std::pair<int, int>> children;    // local indices (child 0, child 1)
  for (const Pending &p : pending) {
    const Split &s = splits[split_of[p.tag]];
    const int i = atom->map(p.tag);
    if (atom->nlocal == atom->nmax) atom->avec->grow(0);
    const int j = atom->nlocal;
    atom->avec->copy(i, j, 0);
    atom->nlocal++;
    tag = atom->tag;
    tag[j] = s.T2;
    children.emplace_back(i, j);

    double **x = atom->x, **v = atom->v, **omega = atom->omega, **angmom = atom->angmom;
    double **quat = atom->quat;
    const Vec3 xP(x[i][0], x[i][1], x[i][2]), vP(v[i][0], v[i][1], v[i][2]);
    const Vec3 wP(omega[i][0], omega[i][1], omega[i][2]);
    double qP[4];
    for (int k = 0; k < 4; k++) qP[k] = quat[i][k];
    const Mat3 RP = quat_to_rotation(qP);
    const AtomVecGrain::Shape parent = avec->shape[i];
    const Vec3 a(s.d[D_A], s.d[D_A + 1], s.d[D_A + 2]);
    const SplitGeometry &g = geo.at(p.tag);
    const double rho = atom->rmass[i] / (g.child[0].volume + g.child[1].volume);
    const double gen = peratom[i][PA_GENERATION] + 1.0;
    const double dist = (g.child[1].centroid - g.child[0].centroid).norm();

    // the parent's bond slots, before the children take them over
    const int nb = atom->num_bond[i];
    std::vector<int> btypes(nb);
    std::vector<tagint> partners(nb);
    std::vector<double> recs((std::size_t) nb * ndata);
    for (int m = 0; m < nb; m++) {
      btypes[m] = atom->bond_type[i][m];
      partners[m] = atom->bond_atom[i][m];
      for (int k = 0; k < ndata; k++) recs[(std::size_t) m * ndata + k] = hist->get_atom_value(i, m, k);
    }
    atom->num_bond[i] = atom->num_bond[j] = 0;

    double Rc[2][9], qc[2][4];
    for (int c = 0; c < 2; c++) {
      const int idx = c ? j : i;
      const SplitChild &ch = g.child[c];
      const Vec3 r = RP * ch.centroid;
      const Vec3 xc = xP + r, vc = vP + wP.cross(r);
      rbsn::quat_mul(qP, s.rq[c], qc[c]);
      const double qn = sqrt(qc[c][0] * qc[c][0] + qc[c][1] * qc[c][1] + qc[c][2] * qc[c][2] +
                             qc[c][3] * qc[c][3]);
      for (int k = 0; k < 4; k++) qc[c][k] /= qn;
      rbsn::quat_to_mat(qc[c], Rc[c]);
      const Mat3 Rk = quat_to_rotation(qc[c]);
      const Vec3 I = rho * ch.moments;
      const Vec3 L = Rk * (I.asDiagonal() * (Rk.transpose() * wP));
      const Vec3 ab = ch.axes.transpose() * a;
      for (int k = 0; k < 3; k++) {
        x[idx][k] = xc[k];
        v[idx][k] = vc[k];
        omega[idx][k] = wP[k];
        angmom[idx][k] = L[k];
        avec->inertia[idx][k] = I[k];
        avec->axis[idx][k] = ab[k];
      }
      for (int k = 0; k < 4; k++) quat[idx][k] = qc[c][k];
      atom->rmass[idx] = rho * ch.volume;
      avec->volume[idx] = ch.volume;
      atom->radius[idx] = ch.inscribed;
      AtomVecGrain::Shape &sh = avec->shape[idx];
      sh.poly = ch.poly;
      sh.h.resize(ch.poly.faces.size());
      for (int f = 0; f < (int) ch.poly.faces.size(); f++) {
        sh.h[f] = ch.origin[f] >= 0 ? parent.h[ch.origin[f]] : dist;
        if (ch.origin[f] < 0) sh.poly.faces[f].tag = c ? s.P : s.T2;
      }
      peratom[idx][PA_GENERATION] = gen;
      peratom[idx][PA_REFUSED] = 0.0;
    }

    // the parent's bonds go to the child that holds their facet; cut facets to both
    for (int m = 0; m < nb; m++) {
      const tagint t = partners[m];
      const int cmask = child_records(s, &recs[(std::size_t) m * ndata], t, out);
      for (int c = 0; c < 2; c++)
        if (cmask & (1 << c)) append_bond(c ? j : i, btypes[m], t, out[c]);
      if (cmask == 3) slots_added++;
      links.insert(links.end(), {(double) s.P, (double) t, (double) cmask});
    }

    // the cleavage facet: a frictional contact that takes over the traction the plane
    // carried at the check
    {
      const SplitChild &c0 = g.child[0];
      const FacetProperties &cap = c0.face_parent[c0.cap];
      const Vec3 cl = xP + RP * cap.centroid, nl = RP * a, sl = RP * cap.s;
      double xa[3], xb[3];
      for (int k = 0; k < 3; k++) {
        xa[k] = atom->x[i][k];
        xb[k] = atom->x[j][k];
      }
      // cap.normal is +a (child 0 lies on the side a.x <= 0): t = n x s as in the record
      rbsn_make_record(cap.area, cl.data(), nl.data(), sl.data(), cap.Jss, cap.Jtt, cap.Jst, dist,
                       xa, xb, Rc[0], Rc[1], qc[0], qc[1], rec.data());
      rec[REC_STATE] = p.mode;
      rec[REC_KW] = kc_cap / bond->contact[btype].kc;
      rec[REC_GOKA] = rec[REC_GOKB] = 0.0;    // a new facet: no estimator weights
      const double *S = s.d + D_STRESS;
      const double sig[9] = {S[0], S[3], S[4], S[3], S[1], S[5], S[4], S[5], S[2]};
      double tr[3], tl[3];
      rbsn::matvec(sig, nl.data(), tr);
      rbsn::cross(nl.data(), sl.data(), tl);
      const double Fn = cap.area * rbsn::dot(tr, nl.data());
      const double Fs = cap.area * rbsn::dot(tr, sl.data());
      const double Ft = cap.area * rbsn::dot(tr, tl);
      const ContactParams cw = {bond->contact[btype].kc * rec[REC_KW],
                                bond->contact[btype].kt * rec[REC_KW], bond->contact[btype].mu};
      fracture::init_history_preloaded(cw, Fn, Fs, Ft, &rec[REC_GAP], &rec[REC_SLIP],
                                       &rec[REC_SLIP + 1]);
      append_bond(i, btype, s.T2, rec.data());
      slots_added++;
      if (!newton) {
        append_bond(j, btype, s.P, rec.data());
        slots_added++;
      }
      if (fix_store_local) {
        const double sn = Fn / cap.area, tau = sqrt(Fs * Fs + Ft * Ft) / cap.area;
        double data[9] = {(double) update->ntimestep, (double) s.P, (double) s.T2,
                          (double) p.mode, xP[0], xP[1], xP[2], sn, tau};
        fix_store_local->add_data(data, i, j);
      }
    }
  }

  // 4. the bonds that neighbours store towards a split grain
  const int nlocal = atom->nlocal;
  std::vector<char> is_child(nlocal, 0);
  for (auto &c : children) is_child[c.first] = is_child[c.second] = 1;
  for (int i = 0; i < nlocal; i++) {
    if (is_child[i]) continue;
    const int nb0 = atom->num_bond[i];
    for (int m = 0; m < nb0; m++) {
      auto it = split_of.find(atom->bond_atom[i][m]);
      if (it == split_of.end()) continue;
      const Split &s = splits[it->second];
      if (atom->bond_atom[i][m] != s.P) continue;
      const tagint t = tag[i];
      for (int k = 0; k < ndata; k++) rec[k] = hist->get_atom_value(i, m, k);
      const int cmask = child_records(s, rec.data(), t, out);
      // the slot keeps the part of child 0 (or the child that holds the facet); child 1's
      // part of a cut facet is a new slot
      const int c = cmask == 2 ? 1 : 0;
      for (int k = 0; k < ndata; k++) hist->update_atom_value(i, m, k, out[c][k]);
      if (c == 1) atom->bond_atom[i][m] = s.T2;
      if (cmask == 3) {
        append_bond(i, atom->bond_type[i][m], s.T2, out[1]);
        slots_added++;
      }
      links.insert(links.end(), {(double) s.P, (double) t, (double) cmask});
    }
  }

  // 5. every rank learns which child each neighbour of a split grain is bonded to
  const std::vector<double> alllinks = allgather(links, comm->nprocs, world);
  std::unordered_map<tagint, std::unordered_map<tagint, int>> link_of;    // P -> partner -> mask
  for (std::size_t k = 0; k + 2 < alllinks.size(); k += 3)
    link_of[(tagint) alllinks[k]][(tagint) alllinks[k + 1]] |= (int) alllinks[k + 2];

  // special lists and the neighbours' faces
  for (auto &c : children) {
    const int i = c.first, j = c.second;
    const Split &s = splits[split_of[tag[i]]];
    auto &lk = link_of[s.P];
    std::vector<tagint> sp(atom->special[i], atom->special[i] + atom->nspecial[i][0]);
    atom->nspecial[i][0] = atom->nspecial[i][1] = atom->nspecial[i][2] = 0;
    atom->nspecial[j][0] = atom->nspecial[j][1] = atom->nspecial[j][2] = 0;
    for (tagint t : sp) {
      auto it = lk.find(t);
      const int cm = it == lk.end() ? 3 : it->second;
      if (cm & 1) special_add(i, t);
      if (cm & 2) special_add(j, t);
    }
    special_add(i, s.T2);
    special_add(j, s.P);
  }
  for (int i = 0; i < nlocal; i++) {
    if (is_child[i]) continue;
    for (int q = 0; q < atom->nspecial[i][0]; q++) {
      const tagint P = atom->special[i][q];
      auto ip = link_of.find(P);
      if (ip == link_of.end()) continue;
      auto it = ip->second.find(tag[i]);
      if (it == ip->second.end()) continue;
      const tagint T2 = splits[split_of[P]].T2;
      auto &faces = avec->shape[i].poly.faces;
      if (it->second == 2) {
        special_replace(i, P, T2);
        for (auto &f : faces)
          if (f.tag == P) f.tag = T2;
      } else if (it->second == 3) {
        special_add(i, T2);
        // the face now borders two grains: it no longer names one neighbour
        for (auto &f : faces)
          if (f.tag == P) f.tag = 0;
      }
    }
  }

  // 6. global counts, the atom map, buffer sizes
  bigint nsplit_mine[3] = {0, 0, slots_added}, nsplit[3];
  for (const Pending &p : pending) nsplit_mine[p.mode == SPLIT_TENSION ? 0 : 1]++;
  MPI_Allreduce(nsplit_mine, nsplit, 3, MPI_LMP_BIGINT, MPI_SUM, world);
  count[C_TENSION] += nsplit[0];
  count[C_SHEAR] += nsplit[1];
  atom->natoms += nsplit[0] + nsplit[1];
  atom->nbonds += newton ? nsplit[2] : nsplit[2] / 2;
  atom->map_init();
  atom->map_set();
  const int maxshape = avec->max_shape_size();
  maxexchange = NPERATOM + 1 + MAX(0, maxshape - maxshape_init);
  pending.clear();
  npending_all = 0;
  if (dt_factor > 0.0) dt_check = 1;
}

/* ----------------------------------------------------------------------
   after splits: lower the time step to dt_factor x the estimate if needed
------------------------------------------------------------------------- */

void FixCleavageSplit::reset_timestep()
{
  dt_check = 0;
  const double est = cdt->compute_scalar();
  const double dt = dt_factor * est;
  if (!(dt > 0.0) || dt >= update->dt) return;
  FixGrainTimestep::set_timestep(lmp, dt);
  count[C_DT] += 1.0;
  if (comm->me == 0)
    utils::logmesg(lmp, "fix cleavage-split: time step lowered to {:.4e} after splits (step {})\n",
                   dt, update->ntimestep);
}

/* ---------------------------------------------------------------------- */

double FixCleavageSplit::compute_vector(int n)
{
  return count[n];
}

/* ----------------------------------------------------------------------
   per-grain values: generation and the refused flag
------------------------------------------------------------------------- */

void FixCleavageSplit::grow_arrays(int nmax)
{
  memory->grow(peratom, nmax, NPERATOM, "cleavage-split:peratom");
  array_atom = peratom;
}

void FixCleavageSplit::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < NPERATOM; k++) peratom[j][k] = peratom[i][k];
}

void FixCleavageSplit::set_arrays(int i)
{
  for (int k = 0; k < NPERATOM; k++) peratom[i][k] = 0.0;
}

int FixCleavageSplit::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NPERATOM; k++) buf[k] = peratom[i][k];
  return NPERATOM;
}

int FixCleavageSplit::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NPERATOM; k++) peratom[nlocal][k] = buf[k];
  return NPERATOM;
}

int FixCleavageSplit::pack_restart(int i, double *buf)
{
  buf[0] = NPERATOM + 1;
  for (int k = 0; k < NPERATOM; k++) buf[1 + k] = peratom[i][k];
  return NPERATOM + 1;
}

void FixCleavageSplit::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < NPERATOM; k++) peratom[nlocal][k] = extra[nlocal][m++];
}

int FixCleavageSplit::size_restart(int /*nlocal*/)
{
  return NPERATOM + 1;
}

int FixCleavageSplit::maxsize_restart()
{
  return NPERATOM + 1;
}

void FixCleavageSplit::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    int size = NCOUNT * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(count, sizeof(double), NCOUNT, fp);
  }
}

void FixCleavageSplit::restart(char *buf)
{
  auto list = (double *) buf;
  for (int k = 0; k < NCOUNT; k++) count[k] = list[k];
}

double FixCleavageSplit::memory_usage()
{
  return (double) atom->nmax * NPERATOM * sizeof(double);
}
