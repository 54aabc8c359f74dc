/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix fictitious-stress (see fix_fictitious_stress.h)
------------------------------------------------------------------------- */

#include "fix_fictitious_stress.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "platform.h"
#include "update.h"

#include "atom_vec_grain.h"
#include "ldem_estimator.h"
#include "ldem_lanczos.h"
#include "ldem_lsq.h"
#include "ldem_rbsn.h"
#include "ldem_record.h"

#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace LDEM;

// per grain: the least-squares sums T (9) and the number of broken bonds (acc), and where
// its cached M^-1 is out of date, M (9) and C (9) (accm) (LDEM::lsq layout; S = R^T T)
using LDEM::lsq::ACC_BROKEN;
using LDEM::lsq::ACCM_C;
using LDEM::lsq::ACCM_M;
using LDEM::lsq::NACCM;
using LDEM::lsq::NACC;
// per local grain: the cached M^-1 (9), usable (1), the broken bonds it was made with (1)
// (symmetric form: M^-1 and usable only with slivers yes, for the grains with slivers,
// sliver_cache; the broken bonds its estimator weights were made with, MI_WBROKEN);
// force average: the grain's nucleus offset in its body frame (3, ghosts too) and the
// correction C of the sums made from it (9; LDEM::lsq, "Grain nuclei")
static constexpr int MI_OK = 9, MI_BROKEN = 10, MI_WBROKEN = 11, MI_P = 12, MI_C = 15, NMI = 24;
// symmetric form with slivers yes, in the columns of MI_P and MI_C (which only the other
// forms use): the grain's sliver tensor S (LDEM::surface_tensor, body frame, xx yy zz xy
// xz yz) and 1 where it is non-zero
static constexpr int MI_Q = 12, MI_QON = 18;
// symmetric form: the grain's nucleus offset in its body frame (3, ghosts too; the
// columns of MI_P for the other forms)
static constexpr int MI_NS = 19;
// largest offset delta of a record's nucleus from its grain's, relative to h, for which
// the bond loop uses the grains' nuclei. Measured on boxes of 1e4 / 1e5 / 1e6 grains:
// 1.2e-11 / 3.5e-9 / 9.6e-9 (the round-off of the data file's geometry in the nucleus fit
// of the worst grain grows with the specimen). After the correction C a bond's term is
// off by |R_A^T R_B - R(q0)| delta, its relative rotation since the reference state times
// delta: against the term itself (the strain times h) a relative error of about delta / h
// where relative rotations are of the order of the strain
static constexpr double NUC_TOL = 1e-6;
// the broken-partner lists travel in slices of this many IDs (stages 7 and 8)
static constexpr int NSLICE = 16;
// symmetric form: pass 1 sums u (x) g (9), the broken bonds and the bonds without valid
// weights (a split facet, a partner outside the group); pass 2, only for grains that
// have either, the least-squares sums T (9) and M (9)
static constexpr int SYM_SG = lsq::sym::ACC_SG, SYM_BROKEN = lsq::sym::ACC_BROKEN,
                     SYM_BAD = lsq::sym::ACC_BAD, NSYM1 = lsq::sym::NACC1,
                     SYM_S = lsq::sym::ACC_S, NACC_SYM = lsq::sym::NACC;
// facet-force forms (fix argument 'force')
enum { FORCE_AVERAGE = 0, FORCE_LEVER = 1, FORCE_COMPACT = 2, FORCE_SYMMETRIC = 3 };
// per grain, symmetric form (ts): T' (9), the estimator used, and for the force pass the
// position and lab-frame nucleus (LDEM::lsq::sym); EST_SURF: shared weights and the sliver
// term (tsc: its T' for the least-squares vectors)
using lsq::sym::EST_LSQ;
using lsq::sym::EST_NONE;
using lsq::sym::EST_OUT;
using lsq::sym::EST_SHARED;
using lsq::sym::EST_SURF;
using lsq::sym::NTS;
using lsq::sym::NTS_FWD;
using lsq::sym::TS_MODE;
using lsq::sym::TS_NUC;
using lsq::sym::TS_X;
// per grain, compact form: lab-frame G (9), lab-frame axis (3), has-estimate flag (1)
static constexpr int GL_AXIS = 9, GL_OK = 12, NGL = 13;

/* ----------------------------------------------------------------------
   fix ID group fictitious-stress E1 E2 G12 nu12 nu23 keyword value ...
     axis ax ay az           isotropy-plane normal for all grains (lab frame)
     force average|symmetric|compact|lever   estimator and force form (default average)
     cond C                  largest condition number of a grain's estimator
     cond/broken C           the same for a grain with broken bonds (default 25)
     slivers yes|no          symmetric form: add the lattice's energy of the slivers
                             between surface (and cracked) grains' nuclei and their free
                             faces (default no)
     check error|warn|no     symmetric form: the stiffness check at the first run
     check/iterations N      its Lanczos iterations (default 60)
------------------------------------------------------------------------- */

FixFictitiousStress::FixFictitiousStress(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), E_R(0.0), fmode(FORCE_AVERAGE),
    condmax(1e8), condbroken(25.0), slivers(-1), check_mode(-1), check_iter(60), check_done(0),
    check_ratio(0.0), check_dtc(0.0),
    nmax(0), acc(nullptr), accm(nullptr), minv(nullptr), stale(nullptr), wb_init(0), ereleased(0.0),
    nresolved(0), comm_round(0), cache_ok(0), cache_natoms(-1),
    sf(nullptr), gl(nullptr), ts(nullptr), tsc(nullptr), wbuf(nullptr), comm_stage(0),
    nacc(NACC), fwd_sigma(0), nskipped(0), nlsq(0), elocal(0.0), facets(nullptr),
    maxfacets(0), srow_ok(0), srow_n(-1), srow_nuc(0), srow_ncalls(-1), srow_nbreak(-1),
    srow_src(nullptr), qm_ok(0), xnuc(nullptr), fused_ready(0), fused_facets(0), fused_springs(0), nuc_valid(0), nuc_ok(0), nuc_step(0),
    nuc_natoms(-1), nuc_ncalls(-1), avec(nullptr), bond(nullptr)
{
  if (narg < 8)
    utils::missing_cmd_args(FLERR, "fix fictitious-stress (E1 E2 G12 nu12 nu23)", error);
  ti.E1 = utils::numeric(FLERR, arg[3], false, lmp);
  ti.E2 = utils::numeric(FLERR, arg[4], false, lmp);
  ti.G12 = utils::numeric(FLERR, arg[5], false, lmp);
  ti.nu12 = utils::numeric(FLERR, arg[6], false, lmp);
  ti.nu23 = utils::numeric(FLERR, arg[7], false, lmp);
  const std::string why = ti_check(ti);
  if (!why.empty())
    error->all(FLERR,
               "Fix fictitious-stress: the transversely isotropic constants E1 {} E2 {} G12 {} "
               "nu12 {} nu23 {} do not give a positive-definite stiffness: {}",
               ti.E1, ti.E2, ti.G12, ti.nu12, ti.nu23, why);
  C = ti_stiffness(ti);

  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Fix fictitious-stress requires atom_style grain");

  int iarg = 8;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "axis") == 0) {
      if (iarg + 4 > narg) utils::missing_cmd_args(FLERR, "fix fictitious-stress axis", error);
      double a[3];
      for (int k = 0; k < 3; k++) a[k] = utils::numeric(FLERR, arg[iarg + 1 + k], false, lmp);
      const double len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      if (!(len > 0.0)) error->all(FLERR, "Fix fictitious-stress axis must be a non-zero vector");
      // overrides the isotropy-plane normals of the data file (stored in the body frames)
      for (int i = 0; i < atom->nlocal; i++) {
        if (!(atom->mask[i] & groupbit)) continue;
        double R[9];
        rbsn::quat_to_mat(atom->quat[i], R);
        for (int k = 0; k < 3; k++)
          avec->axis[i][k] = (R[k] * a[0] + R[3 + k] * a[1] + R[6 + k] * a[2]) / len;
      }
      iarg += 4;
    } else if (strcmp(arg[iarg], "force") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fictitious-stress force", error);
      if (strcmp(arg[iarg + 1], "symmetric") == 0)
        fmode = FORCE_SYMMETRIC;
      else if (strcmp(arg[iarg + 1], "average") == 0)
        fmode = FORCE_AVERAGE;
      else if (strcmp(arg[iarg + 1], "compact") == 0)
        fmode = FORCE_COMPACT;
      else if (strcmp(arg[iarg + 1], "lever") == 0)
        fmode = FORCE_LEVER;
      else
        error->all(FLERR,
                   "Fix fictitious-stress force must be 'average', 'symmetric', 'compact' or "
                   "'lever', not {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "cond") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fictitious-stress cond", error);
      condmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(condmax > 1.0)) error->all(FLERR, "Fix fictitious-stress cond must be > 1");
      iarg += 2;
    } else if (strcmp(arg[iarg], "cond/broken") == 0) {
      if (iarg + 2 > narg)
        utils::missing_cmd_args(FLERR, "fix fictitious-stress cond/broken", error);
      condbroken = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(condbroken > 1.0)) error->all(FLERR, "Fix fictitious-stress cond/broken must be > 1");
      iarg += 2;
    } else if (strcmp(arg[iarg], "slivers") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fictitious-stress slivers", error);
      slivers = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "check") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fictitious-stress check", error);
      if (strcmp(arg[iarg + 1], "error") == 0)
        check_mode = CHECK_ERROR;
      else if (strcmp(arg[iarg + 1], "warn") == 0)
        check_mode = CHECK_WARN;
      else if (strcmp(arg[iarg + 1], "no") == 0)
        check_mode = CHECK_NO;
      else
        error->all(FLERR, "Fix fictitious-stress check must be 'error', 'warn' or 'no', not {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "check/iterations") == 0) {
      if (iarg + 2 > narg)
        utils::missing_cmd_args(FLERR, "fix fictitious-stress check/iterations", error);
      check_iter = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (check_iter < 4 || check_iter > 10000)
        error->all(FLERR, "Fix fictitious-stress check/iterations must be between 4 and 10000");
      iarg += 2;
    } else
      error->all(FLERR, "Unknown fix fictitious-stress keyword {}", arg[iarg]);
  }
  if (slivers > 0 && fmode != FORCE_SYMMETRIC)
    error->all(FLERR, "Fix fictitious-stress slivers needs force symmetric: the other force "
               "forms act on the bonds alone, over the volume the lattice counts");
  if (slivers < 0) slivers = 0;
  // the stiffness check is on by default for the symmetric form, whose stability it decides
  if (check_mode < 0) check_mode = fmode == FORCE_SYMMETRIC ? CHECK_ERROR : CHECK_NO;
  if (check_mode != CHECK_NO && fmode != FORCE_SYMMETRIC)
    error->all(FLERR, "Fix fictitious-stress check needs force symmetric: the stiffness of "
               "the other force forms is not symmetric, and its eigenvalues do not decide "
               "stability");

  // the scalar is the fictitious strain energy (fix_modify energy yes adds it to pe); the
  // vector: grains without an estimate, grains with the least-squares estimate
  scalar_flag = 1;
  extscalar = 1;
  energy_global_flag = 1;
  vector_flag = 1;
  size_vector = 6;
  extvector = 0;
  global_freq = 1;
  virial_global_flag = virial_peratom_flag = 1;
  thermo_virial = 1;
  nacc = fmode == FORCE_SYMMETRIC ? NACC_SYM : NACC;
  comm_forward = fmode == FORCE_COMPACT ? 6 + NGL : (fmode == FORCE_SYMMETRIC ? NTS_FWD + (slivers > 0 ? 9 : 0) + 6 : 6);
  comm_reverse = fmode == FORCE_SYMMETRIC ? nacc : NACCM;    // stage 5 (M, C) the widest
  // the least-squares forms keep each grain's M^-1 with the grain, the symmetric form the
  // count of broken bonds its weights were made with
  maxexchange = NMI;
  FixFictitiousStress::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);

  if (comm->me == 0 && ti_nu12_fraction(ti) > 0.95)
    error->warning(FLERR,
                   "Fix fictitious-stress: nu12 = {} is {:.3f} of its positive-definite limit; "
                   "the stiffness is nearly singular (see the doc page on extreme cases)",
                   ti.nu12, ti_nu12_fraction(ti));
}

/* ---------------------------------------------------------------------- */

FixFictitiousStress::~FixFictitiousStress()
{
  if (minv) atom->delete_callback(id, Atom::GROW);
  memory->destroy(minv);
  memory->destroy(stale);
  memory->destroy(acc);
  memory->destroy(accm);
  memory->destroy(sf);
  memory->destroy(gl);
  memory->destroy(ts);
  memory->destroy(tsc);
  memory->destroy(wbuf);
  memory->destroy(facets);
  memory->destroy(xnuc);
}

int FixFictitiousStress::setmask()
{
  return PRE_REVERSE;
}

/* ---------------------------------------------------------------------- */

void FixFictitiousStress::init()
{
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Fix fictitious-stress requires bond_style rbsn/aniso");
  // the grains' nuclei again at the first step of the run (the records may be new), and
  // the symmetric form's rows of the bonds
  nuc_valid = 0;
  srow_ok = 0;
  qm_ok = 0;
  // one TI stiffness per grain: two of these fixes on the same grain would both act
  for (const auto &f : modify->get_fix_by_style("^fictitious-stress$")) {
    if (f == this) continue;
    int mine = 0, all = 0;
    for (int i = 0; i < atom->nlocal && !mine; i++)
      if ((atom->mask[i] & groupbit) && (atom->mask[i] & f->groupbit)) mine = 1;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
    if (all)
      error->all(FLERR, "Fix fictitious-stress {} and {} act on the same grains; a grain has one "
                 "transversely isotropic stiffness (give the fixes disjoint groups)", id, f->id);
  }
  E_R = bond->E[1];
  for (int t = 2; t <= atom->nbondtypes; t++)
    if (bond->E[t] != E_R)
      error->all(FLERR, "Fix fictitious-stress needs the same E_R on all bond types "
                 "(type 1: {}, type {}: {})", E_R, t, bond->E[t]);
  for (int t = 1; t <= atom->nbondtypes; t++)
    if (bond->alpha[t] != 1.0)
      error->all(FLERR, "Fix fictitious-stress needs the elastically uniform lattice: "
                 "bond_coeff alpha 1 (type {} has alpha {})", t, bond->alpha[t]);
  // breakable bonds that carry a fictitious force are checked here, on the total force
  // (every such fix's group: with two fixes on disjoint groups both decide on their bonds)
  if (bond->fracture_on) bond->defer_groupbit |= groupbit;
  bond->nfict++;
  // the bond loop makes the estimator's sums (the least-squares ones, and for force
  // average the facet data; the symmetric form's first pass) in its own pass over the bonds
  bond->fict = this;
  fused_ready = fused_facets = fused_springs = 0;
  // r-RESPA calls pre_reverse at every level: the fix would add its forces more than once
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix fictitious-stress cannot be used with run_style respa; use "
               "run_style verlet");
  if (comm->me == 0 && fmode == FORCE_SYMMETRIC && bond->fracture_on && !slivers &&
      E_R > ti_min_eigenvalue(C))
    error->warning(FLERR, "Fix fictitious-stress force symmetric with breakable bonds and "
                   "E_R = {:.4g} above the smallest eigenvalue {:.4g} of the TI stiffness: "
                   "C - E_R I is then negative for some strains, and around broken facets, "
                   "where the lattice no longer holds it, the grains' energy is indefinite "
                   "(Asan gneiss UCS at beta = 0: 88 MPa at E_R = E2 against 153 MPa at "
                   "E_R = 34 GPa). Use slivers yes (162 MPa at E_R = E2), or E_R <= {:.4g}",
                   E_R, ti_min_eigenvalue(C), ti_min_eigenvalue(C));
  if (comm->me == 0 && fmode == FORCE_SYMMETRIC) {
    // the total stiffness is lattice (E_R) + fictitious (C - E_R I): positive definite if
    // E_R <= lambda_min(C); above, the fictitious part is negative for some strains and
    // the lattice must outweigh it also for the modes the estimator sees amplified
    const double lmin = ti_min_eigenvalue(C);
    // (with slivers the specimens of the stability study stay positive definite up to
    // 30 lambda_min: the indefinite modes were the slivers')
    if (E_R > 2.0 * lmin && !slivers)
      error->warning(FLERR,
                     "Fix fictitious-stress: E_R = {:.4g} is more than twice the smallest "
                     "eigenvalue {:.4g} of the stiffness of E1 {:.4g} E2 {:.4g} G12 {:.4g} nu12 "
                     "{:.4g} nu23 {:.4g}: C - E_R I is negative for some strains by more than "
                     "half of E_R, and the total stiffness may be indefinite (an undamped run "
                     "then grows exponentially at any time step). E_R <= {:.4g} keeps it "
                     "positive definite for sure, E_R <= {:.4g} did in every test; with "
                     "slivers yes every E_R tested did (up to 30 times that eigenvalue)",
                     E_R, lmin, ti.E1, ti.E2, ti.G12, ti.nu12, ti.nu23, lmin, 2.0 * lmin);
  } else if (comm->me == 0) {
    const double Mmax = ti_max_longitudinal(C);
    if (E_R < 0.25 * Mmax)
      error->warning(FLERR,
                     "Fix fictitious-stress: E_R = {} is below a quarter of the largest "
                     "longitudinal modulus {} of the TI stiffness; short-wavelength modes "
                     "are then soft and lightly damped runs may grow (keep E_R between "
                     "(E1+E2)/2 and max(E1, E2))",
                     E_R, Mmax);
  }
}

double FixFictitiousStress::stiffening() const
{
  if (!(E_R > 0.0)) return 1.0;
  return MAX(1.0, ti_max_longitudinal(C) / E_R);
}

/* ---------------------------------------------------------------------- */

void FixFictitiousStress::grow()
{
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(acc);
    memory->destroy(accm);
    memory->destroy(sf);
    memory->destroy(gl);
    memory->destroy(ts);
    memory->destroy(tsc);
    memory->destroy(xnuc);
    memory->destroy(stale);
    memory->create(acc, nmax, nacc, "fictitious-stress:acc");
    // (symmetric form: the nuclei's candidates, and with slivers the old least-squares
    // sums at a re-solve)
    memory->create(accm, nmax, NACCM, "fictitious-stress:accm");
    if (fmode == FORCE_SYMMETRIC) memory->create(xnuc, nmax, 3, "fictitious-stress:xnuc");
    memory->create(stale, nmax, "fictitious-stress:stale");
    memory->create(sf, nmax, 6, "fictitious-stress:sf");
    if (fmode == FORCE_COMPACT) memory->create(gl, nmax, NGL, "fictitious-stress:gl");
    if (fmode == FORCE_SYMMETRIC) memory->create(ts, nmax, NTS, "fictitious-stress:ts");
    if (fmode == FORCE_SYMMETRIC && slivers) memory->create(tsc, nmax, 9, "fictitious-stress:tsc");
  }
}

/* ----------------------------------------------------------------------
   called by bond_style rbsn/aniso at the start of its force loop (runs, not
   minimization): the accumulators of this step, zeroed, for the bond loop to
   make the least-squares sums in; with force average also the per-bond facet
   data for apply_forces() (*facet; else nullptr), with force symmetric the
   rows of the bonds (sym_rows) for its first pass.  compute_strain_and_stress()
   (compute_symmetric()) then skips its own loop over the bonds; *merged: the
   bond loop leaves its springs to this fix's pre_reverse (one fix only).
------------------------------------------------------------------------- */

double **FixFictitiousStress::begin_tally(double ***facet, int *mode, int merge_ok, int *merged)
{
  grow();
  const int nall = atom->nlocal + atom->nghost;
  // the symmetric form's first pass (its least-squares sums follow only where needed)
  const int nzero = fmode == FORCE_SYMMETRIC ? nsym1() : NACC;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < nzero; k++) acc[i][k] = 0.0;
  fused_ready = 1;
  *facet = nullptr;
  *mode = fmode == FORCE_SYMMETRIC ? 3 : (fmode == FORCE_AVERAGE ? 2 : 1);
  if (nuc_step && fmode == FORCE_AVERAGE) *mode = 4;
  if (fmode == FORCE_SYMMETRIC) {
    // the symmetric form's rows of the bonds (made again where they are out of date); with
    // one fix the springs follow with its forces (BondRBSNAniso::springs_and_symmetric)
    *merged = fused_springs = merge_ok;
    fused_facets = 1;
    *facet = sym_rows();
    return acc;
  }
  *merged = fused_springs = merge_ok && fmode == FORCE_AVERAGE;
  if (fused_springs) {
    fused_facets = 0;
    return acc;
  }
  if (fmode == FORCE_AVERAGE) {
    grow_facets();
    fused_facets = 1;
    *facet = facets;
  }
  return acc;
}

/* ----------------------------------------------------------------------
   called by bond_style rbsn/aniso before it makes this step's rotations
   (runs): with force average, every grain's nucleus offset in its body frame
   (rows of minv from column *col, local grains and ghosts), for the bond
   loop to take D from the grains' lab-frame nuclei (LDEM::lsq, "Grain
   nuclei"); nullptr where the records' own offsets are used
------------------------------------------------------------------------- */

double **FixFictitiousStress::nucleus_offsets(int *col)
{
  nuc_step = 0;
  if (fmode != FORCE_AVERAGE && fmode != FORCE_SYMMETRIC) return nullptr;
  refresh_nuclei();
  if (!nuc_ok) return nullptr;
  nuc_step = 1;
  *col = nuc_col();
  return minv;
}

int FixFictitiousStress::nsym1() const
{
  return slivers ? SYM_S + 9 : NSYM1;
}

int FixFictitiousStress::nsrow() const
{
  return slivers ? lsq::sym::NSROW_LS : lsq::sym::NSROW;
}

int FixFictitiousStress::nuc_col() const
{
  return fmode == FORCE_SYMMETRIC ? MI_NS : MI_P;
}

// the grains' nucleus offsets, made or handed to new ghosts where needed (all ranks)
void FixFictitiousStress::refresh_nuclei()
{
  if (!nuc_valid || atom->natoms != nuc_natoms) compute_nuclei();
  else if (neighbor->ncalls != nuc_ncalls) {
    comm_stage = 9;
    comm->forward_comm(this);    // the ghosts' offsets (new ghosts)
    comm_stage = 0;
    nuc_ncalls = neighbor->ncalls;
  }
}

// the per-bond data of the force pass: facet data (force average, lsq::NFACET per bond)
// or the symmetric form's rows (lsq::sym::NSROW per bond)
void FixFictitiousStress::grow_facets()
{
  const int nb = neighbor->nbondlist;
  if (nb <= maxfacets) return;
  maxfacets = nb + nb / 4 + 16;
  memory->destroy(facets);
  memory->create(facets, maxfacets, fmode == FORCE_SYMMETRIC ? nsrow() : lsq::NFACET,
                 "fictitious-stress:facets");
}

/* ---------------------------------------------------------------------- */

void FixFictitiousStress::setup_pre_reverse(int eflag, int vflag)
{
  // weights of bonds made since the last run (a fresh data file; the bond records exist
  // from the setup force evaluation on)
  if (fmode == FORCE_SYMMETRIC) {
    bond->ensure_records();
    if (!wb_init) {
      // the records' weights were made with no broken bond or (restart) are the re-solved
      // ones of the present damage: a grain with broken bonds is re-solved at its first
      // step, to the same weights
      // slivers: the sliver tensors of the present damage (a restart or data file with
      // broken bonds: the broken facets are faces without a bond, as at the re-solve of
      // the first step, which then releases no sliver energy)
      int damaged = 0;
      if (slivers) {
        double **bondstore = bond->history()->bondstore;
        int mine = 0;
        for (int n = 0; n < neighbor->nbondlist && !mine; n++)
          if (neighbor->bondlist[n][2] > 0 && bondstore[n][REC_STATE] != BOND_INTACT) mine = 1;
        MPI_Allreduce(&mine, &damaged, 1, MPI_INT, MPI_MAX, world);
        if (damaged) broken_lists();
      }
      std::vector<char> cut;
      for (int i = 0; i < atom->nlocal; i++) {
        minv[i][MI_WBROKEN] = 0.0;
        const auto &sh = avec->shape[i];
        cut.assign(sh.poly.faces.size(), 0);
        if (damaged)
          for (std::size_t f = 0; f < cut.size(); f++)
            for (tagint t : blist[i])
              if (sh.poly.faces[f].tag > 0 && t == sh.poly.faces[f].tag) cut[f] = 1;
        const LDEM::Mat3 S = LDEM::surface_tensor(sh.poly, sh.h, &cut);
        set_surface(i, S.data());
      }
      wb_init = 1;
      srow_ok = 0;    // (the rows' SR_LS: the grains with slivers)
      qm_ok = 0;
    }
    setup_weights();
    // the bond loop of this setup made its sums before the weights were set
    fused_ready = 0;
  }
  // the bonds may have changed since the last run (delete_bonds, groups, a data file)
  cache_ok = 0;
  pre_reverse(eflag, vflag);
}

/* ----------------------------------------------------------------------
   stiffness check, once, at the setup of the first run (the forces of the
   present state are final here): extreme eigenvalues of the mass-weighted
   total stiffness M^-1/2 K M^-1/2 of the specimen (lattice + this fix, every
   grain free, 6 degrees of freedom each) by the Lanczos iteration, with K v
   from finite differences of the forces (check_forces).  The lowest Ritz
   value bounds the lowest eigenvalue from above (interlacing), so a negative
   one proves the stiffness indefinite; the highest gives the critical step
   of explicit integration, 2 / omega_max.
------------------------------------------------------------------------- */

void FixFictitiousStress::setup(int /*vflag*/)
{
  if (check_mode == CHECK_NO || check_done) return;
  check_done = 1;
  stiffness_check();
}

// forces and torques (6 per local grain) of the bonds and this fix at the present
// positions and orientations, as Verlet makes them
void FixFictitiousStress::check_forces(double *out)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  comm->forward_comm();    // x and quat of the ghosts
  double **f = atom->f, **t = atom->torque;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < 3; k++) f[i][k] = t[i][k] = 0.0;
  force->bond->compute(0, 0);
  pre_reverse(0, 0);
  if (force->newton) comm->reverse_comm();
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      out[6 * i + k] = f[i][k];
      out[6 * i + 3 + k] = t[i][k];
    }
}

void FixFictitiousStress::stiffness_check()
{
  if (bond->fracture_on) {
    if (comm->me == 0)
      utils::logmesg(lmp, "Fix fictitious-stress {}: stiffness check skipped (breakable bonds: "
                     "the trial displacements could break them)\n", id);
    return;
  }
  const double t0 = platform::walltime();
  const int nlocal = atom->nlocal;
  const int n6 = 6 * nlocal;
  double **x = atom->x, **quat = atom->quat;
  double **f = atom->f, **tq = atom->torque;
  // the present state, restored at the end
  std::vector<double> x0(3 * nlocal), q0(4 * nlocal), fsave(n6);
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 3; k++) {
      x0[3 * i + k] = x[i][k];
      fsave[6 * i + k] = f[i][k];
      fsave[6 * i + 3 + k] = tq[i][k];
    }
    for (int k = 0; k < 4; k++) q0[4 * i + k] = quat[i][k];
  }
  // M^-1/2: 1/sqrt(m) for translations, R diag(1/sqrt(I)) R^T for rotations (lab frame)
  std::vector<double> sm(nlocal), Rm(9 * nlocal);
  double vloc = 0.0, ntot = 0.0;
  for (int i = 0; i < nlocal; i++) {
    sm[i] = 1.0 / sqrt(atom->rmass[i]);
    rbsn::quat_to_mat(quat[i], &Rm[9 * i]);
    vloc += avec->volume[i];
  }
  double vsum = 0.0, nloc = nlocal;
  MPI_Allreduce(&vloc, &vsum, 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&nloc, &ntot, 1, MPI_DOUBLE, MPI_SUM, world);
  const double dmean = cbrt(vsum / ntot);
  auto rot_scale = [&](int i, const double *in, double *outv) {
    const double *R = &Rm[9 * i];
    double b[3];
    for (int k = 0; k < 3; k++)
      b[k] = (R[k] * in[0] + R[3 + k] * in[1] + R[6 + k] * in[2]) / sqrt(avec->inertia[i][k]);
    rbsn::matvec(R, b, outv);
  };
  auto dot = [&](const std::vector<double> &a, const std::vector<double> &b) {
    double l = 0.0, g = 0.0;
    for (int k = 0; k < n6; k++) l += a[k] * b[k];
    MPI_Allreduce(&l, &g, 1, MPI_DOUBLE, MPI_SUM, world);
    return g;
  };
  std::vector<double> F0(n6), F1(n6), u(n6);
  check_forces(F0.data());
  // A w = M^-1/2 K M^-1/2 w, K u = -(F(x + s u) - F(x)) / s, s: 1e-7 of a grain size
  auto apply = [&](const std::vector<double> &w, std::vector<double> &out) {
    double umax[2] = {0.0, 0.0}, ug[2];
    for (int i = 0; i < nlocal; i++) {
      for (int k = 0; k < 3; k++) u[6 * i + k] = sm[i] * w[6 * i + k];
      rot_scale(i, &w[6 * i + 3], &u[6 * i + 3]);
      for (int k = 0; k < 3; k++) {
        umax[0] = MAX(umax[0], fabs(u[6 * i + k]));
        umax[1] = MAX(umax[1], fabs(u[6 * i + 3 + k]) * dmean);
      }
    }
    MPI_Allreduce(umax, ug, 2, MPI_DOUBLE, MPI_MAX, world);
    const double s = 1e-7 * dmean / MAX(MAX(ug[0], ug[1]), 1e-300);
    for (int i = 0; i < nlocal; i++) {
      for (int k = 0; k < 3; k++) x[i][k] = x0[3 * i + k] + s * u[6 * i + k];
      // q = (1, s theta / 2) * q0, normalized
      const double dq[4] = {1.0, 0.5 * s * u[6 * i + 3], 0.5 * s * u[6 * i + 4],
                            0.5 * s * u[6 * i + 5]};
      double qn[4];
      rbsn::quat_mul(dq, &q0[4 * i], qn);
      const double qq = sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3]);
      for (int k = 0; k < 4; k++) quat[i][k] = qn[k] / qq;
    }
    check_forces(F1.data());
    for (int i = 0; i < nlocal; i++) {
      for (int k = 0; k < 3; k++) out[6 * i + k] = -sm[i] * (F1[6 * i + k] - F0[6 * i + k]) / s;
      double dt[3];
      for (int k = 0; k < 3; k++) dt[k] = -(F1[6 * i + 3 + k] - F0[6 * i + 3 + k]) / s;
      rot_scale(i, dt, &out[6 * i + 3]);
    }
  };

  // Lanczos (no re-orthogonalization: the extreme Ritz values are reliable)
  std::vector<double> w(n6), wprev(n6, 0.0), z(n6), alpha, beta;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 6; k++) w[6 * i + k] = LDEM::lanczos::start_component(atom->tag[i], k);
  double nw = sqrt(dot(w, w));
  for (auto &v : w) v /= nw;
  double bprev = 0.0;
  int iters = 0;
  for (int j = 0; j < check_iter; j++) {
    apply(w, z);
    const double a = dot(w, z);
    for (int k = 0; k < n6; k++) z[k] -= a * w[k] + bprev * wprev[k];
    const double b = sqrt(dot(z, z));
    alpha.push_back(a);
    iters = j + 1;
    if (!(b > 1e-14 * fabs(a)) || j + 1 == check_iter) break;
    beta.push_back(b);
    wprev.swap(w);
    for (int k = 0; k < n6; k++) w[k] = z[k] / b;
    bprev = b;
  }
  const double lmin = LDEM::lanczos::eigenvalue(alpha.data(), beta.data(), iters, 0);
  const double lmax = LDEM::lanczos::eigenvalue(alpha.data(), beta.data(), iters, iters - 1);

  // the present state back: positions, orientations, the fix's per-grain data, forces
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 3; k++) x[i][k] = x0[3 * i + k];
    for (int k = 0; k < 4; k++) quat[i][k] = q0[4 * i + k];
  }
  check_forces(F1.data());
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      f[i][k] = fsave[6 * i + k];
      tq[i][k] = fsave[6 * i + 3 + k];
    }
  for (int i = nlocal; i < nlocal + atom->nghost; i++)
    for (int k = 0; k < 3; k++) f[i][k] = tq[i][k] = 0.0;

  check_ratio = lmax > 0.0 ? lmin / lmax : 0.0;
  check_dtc = lmax > 0.0 ? 2.0 / sqrt(lmax) : 0.0;
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix fictitious-stress {}: stiffness check ({} Lanczos iterations, "
                   "{:.3g} s): eigenvalues of M^-1 K from {:.4g} to {:.4g} 1/s^2 (lowest / "
                   "highest {:.3g}); critical time step 2/omega_max = {:.4g}\n",
                   id, iters, platform::walltime() - t0, lmin, lmax, check_ratio, check_dtc);
  // a negative Ritz value proves a negative eigenvalue; finite differences of the forces
  // are good to about 1e-7 of the largest
  if (check_ratio < -1e-5) {
    const auto msg = fmt::format(
        "Fix fictitious-stress: the total stiffness (lattice + fictitious) of this specimen "
        "is indefinite: its lowest eigenvalue is at most {:.3g} of the highest, so an "
        "undamped run grows by e every {:.3g} s at any time step. E_R = {:.4g} with E1 {:.4g} "
        "E2 {:.4g} G12 {:.4g} nu12 {:.4g} nu23 {:.4g}: lower E_R (E_R <= {:.4g}, the "
        "smallest eigenvalue of C, keeps the stiffness positive definite for sure)",
        check_ratio, 1.0 / sqrt(-lmin), E_R, ti.E1, ti.E2, ti.G12, ti.nu12, ti.nu23,
        ti_min_eigenvalue(C));
    if (check_mode == CHECK_ERROR) error->all(FLERR, msg);
    if (comm->me == 0) error->warning(FLERR, msg);
  }
}

void FixFictitiousStress::pre_reverse(int /*eflag*/, int vflag)
{
  v_init(vflag);
  bond->ensure_records();
  const int newton = force->newton_bond;
  if (fmode == FORCE_SYMMETRIC) {
    compute_symmetric();
    const int v = vflag_global;
    if (fused_springs) {
      // the bond style's springs and this fix's forces in one pass over the bonds
      fused_springs = 0;
      bond->springs_and_symmetric(ts, tsc, sf, facets, virial, v);
      return;
    }
    if (bond->fracture_on) {
      if (v) newton ? apply_symmetric<1, 1, 1>() : apply_symmetric<0, 1, 1>();
      else newton ? apply_symmetric<1, 0, 1>() : apply_symmetric<0, 0, 1>();
    } else {
      if (v) newton ? apply_symmetric<1, 1, 0>() : apply_symmetric<0, 1, 0>();
      else newton ? apply_symmetric<1, 0, 0>() : apply_symmetric<0, 0, 0>();
    }
    return;
  }
  compute_strain_and_stress();
  if (fused_springs) {
    // force average without fracture: the bond style's springs and this fix's facet
    // forces in one pass over the bonds
    fused_springs = 0;
    bond->springs_and_traction(sf, groupbit, virial, vflag_global);
    return;
  }
  if (bond->fracture_on) dispatch<1>(newton, vflag_global);
  else dispatch<0>(newton, vflag_global);
}

template <int FRAC> void FixFictitiousStress::dispatch(int newton, int vflag)
{
  if (fmode == FORCE_COMPACT) dispatch_mode<FORCE_COMPACT, FRAC>(newton, vflag);
  else if (fmode == FORCE_LEVER) dispatch_mode<FORCE_LEVER, FRAC>(newton, vflag);
  else dispatch_mode<FORCE_AVERAGE, FRAC>(newton, vflag);
}

template <int MODE, int FRAC> void FixFictitiousStress::dispatch_mode(int newton, int vflag)
{
  if (vflag) {
    if (newton) apply_forces<1, MODE, 1, FRAC>();
    else apply_forces<0, MODE, 1, FRAC>();
  } else {
    if (newton) apply_forces<1, MODE, 0, FRAC>();
    else apply_forces<0, MODE, 0, FRAC>();
  }
}

/* ----------------------------------------------------------------------
   M^-1 of a grain's least-squares estimator by cofactors, if its Frobenius
   condition number (an upper bound of the 2-norm one) is below cmax
------------------------------------------------------------------------- */

static bool lsq_inverse(const double *M, double cmax, double *Mi)
{
  Mi[0] = M[4] * M[8] - M[5] * M[7];
  Mi[1] = M[2] * M[7] - M[1] * M[8];
  Mi[2] = M[1] * M[5] - M[2] * M[4];
  Mi[3] = M[5] * M[6] - M[3] * M[8];
  Mi[4] = M[0] * M[8] - M[2] * M[6];
  Mi[5] = M[2] * M[3] - M[0] * M[5];
  Mi[6] = M[3] * M[7] - M[4] * M[6];
  Mi[7] = M[1] * M[6] - M[0] * M[7];
  Mi[8] = M[0] * M[4] - M[1] * M[3];
  const double det = M[0] * Mi[0] + M[1] * Mi[3] + M[2] * Mi[6];
  double nM = 0.0, nMi = 0.0;
  for (int k = 0; k < 9; k++) {
    nM += M[k] * M[k];
    nMi += Mi[k] * Mi[k];
  }
  if (!(det > 0.0) || nM * nMi > cmax * cmax * det * det) return false;
  const double idet = 1.0 / det;
  for (int k = 0; k < 9; k++) Mi[k] *= idet;
  return true;
}

// G = S M^-1 of the least-squares estimator and its strain e = sym(G)
static inline void lsq_strain(const double *S, const double *Mi, double *G, double *e)
{
  lsq::times_minv(S, Mi, G);
  lsq::sym_part(G, e);
}

// a symmetric 3x3 tensor (row-major) as xx yy zz xy xz yz
// the matrix that turns a bond end's least-squares vector A n (lab) into the force of an
// energy whose derivative by the grain's least-squares strain is V s: T = s_l R V M^-1 R^T
// (s_l the lab-frame s)
static inline void lsq_force_matrix(const double *R, double V, const double *Mi,
                                    const double *sl, double *T)
{
  double VMi[9], ml[9];
  for (int k = 0; k < 9; k++) VMi[k] = V * Mi[k];
  rbsn::rotate_tensor(R, VMi, ml);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      T[3 * p + q] = sl[3 * p] * ml[q] + sl[3 * p + 1] * ml[3 + q] + sl[3 * p + 2] * ml[6 + q];
}

// T := T R (3x3, row-major)
static inline void times_rotation(double *T, const double *R)
{
  double t[9];
  for (int k = 0; k < 9; k++) t[k] = T[k];
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      T[3 * p + q] = t[3 * p] * R[q] + t[3 * p + 1] * R[3 + q] + t[3 * p + 2] * R[6 + q];
}

static inline void to_voigt(const double *t, double *v)
{
  v[0] = t[0];
  v[1] = t[4];
  v[2] = t[8];
  v[3] = t[1];
  v[4] = t[2];
  v[5] = t[5];
}

/* ----------------------------------------------------------------------
   strain estimate per grain (corotational least squares on nucleus
   displacements, in the grain's body frame) and its fictitious stress
------------------------------------------------------------------------- */

void FixFictitiousStress::compute_strain_and_stress()
{
  grow();
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  double **x = atom->x;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();
  const int frac = bond->fracture_on;

  // The sums are usually made by bond_style rbsn/aniso in its own loop over the bonds
  // (begin_tally(), fused_ready): then only the communication and the per-grain part
  // are left here.  The same loop otherwise.
  if (!fused_ready) {
    for (int i = 0; i < nall; i++)
      for (int k = 0; k < NACC; k++) acc[i][k] = 0.0;
    for (int n = 0; n < nbondlist; n++) {
      if (bondlist[n][2] <= 0) continue;
      if (!(mask[bondlist[n][0]] & mask[bondlist[n][1]] & groupbit)) continue;
      const double *rec = bondstore[n];
      int a = bondlist[n][0], b = bondlist[n][1];
      record::order_ends(tag, a, b);
      if (frac && rec[REC_STATE] != BOND_INTACT) {
        // broken facets leave the estimate; count them for the conditioning test
        if (newton || a < nlocal) acc[a][ACC_BROKEN] += 1.0;
        if (newton || b < nlocal) acc[b][ACC_BROKEN] += 1.0;
        continue;
      }
      lsq::tally_bond(rec, x[a], x[b], rot[a], rot[b], nullptr,
                      (newton || a < nlocal) ? acc[a] : nullptr,
                      (newton || b < nlocal) ? acc[b] : nullptr);
    }
  }
  // this step's sums from the grains' nuclei: their corrections C below
  const int use_nuc = fused_ready && nuc_step;
  fused_ready = 0;
  nuc_step = 0;
  if (newton) {
    comm->reverse_comm(this);    // acc: T and the broken bonds, 10 values per grain
  }
  update_lsq_cache();

  bigint skipped = 0;
  elocal = 0.0;
  const int compact = fmode == FORCE_COMPACT;
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 6; k++) sf[i][k] = 0.0;
    if (compact) gl[i][GL_OK] = 0.0;
    if (!(atom->mask[i] & groupbit)) continue;
    // a grain that lost bonds must keep a well-conditioned estimate (cond/broken): an
    // estimate from a few nearly coplanar bonds amplifies the noise of a damaged grain
    const double *T = acc[i], *Mi = minv[i];
    if (Mi[MI_OK] == 0.0) {
      skipped++;
      continue;
    }
    // in the lab frame: the gradient R G R^T, the strain, the axis R a and the stress
    const double *R = rot[i];
    double Gl[9], e[9], al[3], sl[9], Tc[9];
    if (use_nuc) {
      // T + R C: the sums with the records' own nucleus offsets
      const double *Cg = Mi + MI_C;
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++)
          Tc[3 * p + q] = T[3 * p + q] +
              (R[3 * p] * Cg[q] + R[3 * p + 1] * Cg[3 + q] + R[3 * p + 2] * Cg[6 + q]);
      T = Tc;
    }
    lsq::lab_gradient(T, Mi, R, Gl);
    lsq::sym_part(Gl, e);
    rbsn::matvec(R, avec->axis[i], al);
    ti_stress(C, al, e, E_R, sl);
    for (int k = 0; k < 9; k++) elocal += 0.5 * avec->volume[i] * e[k] * sl[k];
    to_voigt(sl, sf[i]);
    if (compact) {
      // lab-frame gradient and axis: the facets correct the normal part of G
      double *g = gl[i];
      for (int k = 0; k < 9; k++) g[k] = Gl[k];
      for (int k = 0; k < 3; k++) g[GL_AXIS + k] = al[k];
      g[GL_OK] = 1.0;
    }
  }
  nskipped = skipped;
  comm->forward_comm(this);    // sf: 6 values per grain (+ gl: 13 with force compact)
}

/* ----------------------------------------------------------------------
   force average: each grain's nucleus offset in its body frame (minv, MI_P),
   that of the record of its bond to the partner with the smallest ID, on
   every rank the same (ghost ends offer theirs to the owners, the owners'
   go to the ghosts); the bond loop then takes D from the grains' lab-frame
   nuclei.  Used only if every record's offsets lie within NUC_TOL h of
   their grains' (else the records' own, rotated per bond, as before).
   Again at the first step of a run and after a split; the ghosts' at every
   reneighbouring.  C follows in update_lsq_cache.
------------------------------------------------------------------------- */

// compute_nuclei's rule: c = (partner ID, offset; ID -1: none) takes the offset of the
// record to the partner with the smallest ID
static void nucleus_candidate(double *c, double partner, const double *p)
{
  if (c[0] < 0.0 || partner < c[0]) {
    c[0] = partner;
    for (int k = 0; k < 3; k++) c[1 + k] = p[k];
  }
}

void FixFictitiousStress::compute_nuclei()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  grow();
  // scratch in accm (M is summed afresh this step): partner ID (-1: none), offset
  for (int i = 0; i < nall; i++) {
    accm[i][0] = -1.0;
    for (int k = 1; k < 4; k++) accm[i][k] = 0.0;
  }
  auto offer = [&](int i, tagint partner, const double *p) {
    nucleus_candidate(accm[i], (double) partner, p);
  };
  // the intact bonds only: a broken facet's record (a contact, such as a split's cleavage
  // facet, whose nuclei are the grains' centres) never enters the sums
  const int frac = bond->fracture_on;
  auto each_intact = [&](auto &&fn) {
    for (int n = 0; n < nbondlist; n++) {
      if (bondlist[n][2] <= 0) continue;
      int a = bondlist[n][0], b = bondlist[n][1];
      record::order_ends(tag, a, b);
      const double *rec = bondstore[n];
      if (frac && rec[REC_STATE] != BOND_INTACT) continue;
      fn(a, b, rec);
    }
  };
  each_intact([&](int a, int b, const double *rec) {
    offer(a, tag[b], rec + REC_PA);
    offer(b, tag[a], rec + REC_PB);
  });
  if (force->newton_bond) {
    comm_stage = 10;
    comm->reverse_comm(this);
  }
  const int nc = nuc_col();
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) minv[i][nc + k] = accm[i][1 + k];
  comm_stage = 9;
  comm->forward_comm(this);
  comm_stage = 0;
  nuc_ncalls = neighbor->ncalls;
  double dmax = 0.0;
  each_intact([&](int a, int b, const double *rec) {
    const double ih = 1.0 / rec[REC_H];
    for (int k = 0; k < 3; k++) {
      dmax = MAX(dmax, fabs(minv[a][nc + k] - rec[REC_PA + k]) * ih);
      dmax = MAX(dmax, fabs(minv[b][nc + k] - rec[REC_PB + k]) * ih);
    }
  });
  double delta = 0.0;
  MPI_Allreduce(&dmax, &delta, 1, MPI_DOUBLE, MPI_MAX, world);
  nuc_ok = delta <= NUC_TOL;
  nuc_valid = 1;
  nuc_natoms = atom->natoms;
  cache_ok = 0;    // C for these offsets, this step
  srow_ok = 0;     // (symmetric form) the rows' reference vectors for them
  qm_ok = 0;
}

/* ----------------------------------------------------------------------
   least-squares forms: M^-1 of the grains whose set of intact bonds changed
   (all of them after a setup or a split; with breakable bonds, those whose
   count of broken bonds is not the one their M^-1 was made with).  M is a
   sum over the grain's intact bonds of body-frame constants of their
   records, so it is summed again only here, in the bonds' order, and the
   estimate is the one a sum at every step would give, to the bit.  Without
   breakable bonds and splits this runs once per run.  A grain with a
   broken bond keeps an estimate only if its M is well conditioned
   (cond/broken).
------------------------------------------------------------------------- */

void FixFictitiousStress::update_lsq_cache()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  const int *mask = atom->mask;
  const int all = !cache_ok || atom->natoms != cache_natoms;
  if (!all && !bond->fracture_on) return;
  int nstale = 0;
  for (int i = 0; i < nlocal; i++) {
    stale[i] = (mask[i] & groupbit) && (all || minv[i][MI_BROKEN] != acc[i][ACC_BROKEN]);
    nstale += stale[i] != 0.0;
  }
  if (!all) {
    int any = 0;
    MPI_Allreduce(&nstale, &any, 1, MPI_INT, MPI_MAX, world);
    if (!any) return;
  }
  if (newton) {
    comm_stage = 6;
    comm->forward_comm(this);    // the stale flags of the ghosts, whose bonds sum here
  }
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  const int frac = bond->fracture_on;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < NACCM; k++) accm[i][k] = 0.0;
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    const int la = (newton || a < nlocal) && stale[a] != 0.0;
    const int lb = (newton || b < nlocal) && stale[b] != 0.0;
    if (!(la || lb)) continue;
    if (!(mask[a] & mask[b] & groupbit)) continue;
    const double *rec = bondstore[n];
    if (frac && rec[REC_STATE] != BOND_INTACT) continue;
    lsq::tally_bond_m(rec, la ? accm[a] + ACCM_M : nullptr, lb ? accm[b] + ACCM_M : nullptr);
    if (nuc_ok)
      lsq::tally_bond_c(rec, minv[a] + MI_P, minv[b] + MI_P, la ? accm[a] + ACCM_C : nullptr,
                        lb ? accm[b] + ACCM_C : nullptr);
  }
  if (newton) {
    comm_stage = 5;
    comm->reverse_comm(this);    // M and C: 18 values per grain
  }
  comm_stage = 0;
  for (int i = 0; i < nlocal; i++) {
    if (stale[i] == 0.0) continue;
    double *Mi = minv[i];
    const double cmax = acc[i][ACC_BROKEN] > 0.0 ? MIN(condmax, condbroken) : condmax;
    Mi[MI_OK] = lsq_inverse(accm[i] + ACCM_M, cmax, Mi) ? 1.0 : 0.0;
    Mi[MI_BROKEN] = acc[i][ACC_BROKEN];
    for (int k = 0; k < 9; k++) Mi[MI_C + k] = nuc_ok ? accm[i][ACCM_C + k] : 0.0;
  }
  cache_ok = 1;
  cache_natoms = atom->natoms;
}

/* ----------------------------------------------------------------------
   symmetric form: the IDs of every grain's broken partners (blist, local
   grains and ghosts).  Each rank lists the broken bonds of its bond list on
   the ends it keeps; with newton bond the ghosts' lists go to their owners
   (stage 7), then the owners' full lists to all ghosts (stage 8), in slices
   of NSLICE IDs.
------------------------------------------------------------------------- */

void FixFictitiousStress::broken_lists()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  double **bondstore = bond->history()->bondstore;
  blist.assign(nall, {});
  for (int n = 0; n < neighbor->nbondlist; n++) {
    if (bondlist[n][2] <= 0 || bondstore[n][REC_STATE] == BOND_INTACT) continue;
    const int a = bondlist[n][0], b = bondlist[n][1];
    if (newton || a < nlocal) blist[a].push_back(tag[b]);
    if (newton || b < nlocal) blist[b].push_back(tag[a]);
  }
  auto slices = [&](int i0, int i1) {
    int mine = 0, all = 0;
    for (int i = i0; i < i1; i++) mine = MAX(mine, (int) blist[i].size());
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
    return (all + NSLICE - 1) / NSLICE;
  };
  if (newton) {
    const int nr = slices(nlocal, nall);
    comm_stage = 7;
    for (comm_round = 0; comm_round < nr; comm_round++) comm->reverse_comm(this, NSLICE);
  }
  const int nf = slices(0, nlocal);
  for (int i = nlocal; i < nall; i++) blist[i].clear();
  comm_stage = 8;
  for (comm_round = 0; comm_round < nf; comm_round++) comm->forward_comm(this, NSLICE);
  comm_stage = 0;
  comm_round = 0;
}

/* ----------------------------------------------------------------------
   symmetric form: the estimator weights of grains (LDEM::estimator_weights,
   body frame), computed by each grain from its own polyhedron and handed to
   the bond record of each facet, wherever the record is stored (one face
   slot per round of forward communication, as the bond style stores its
   records).  Broken facets are surface faces, and a facet's ring leaves out
   the grains whose bond to either side is broken (blist of the grain and of
   its neighbours).  after_rupture = 0: every grain, once per new set of
   bonds (records without weights); 1: the grains flagged in solved[].
------------------------------------------------------------------------- */

void FixFictitiousStress::setup_weights(int after_rupture)
{
  auto hist = bond->history();
  const int nlocal = atom->nlocal;
  if (!after_rupture) {
    int pending = 0;
    double **bondstore = hist->bondstore;
    int **bondlist = neighbor->bondlist;
    for (int n = 0; n < neighbor->nbondlist && !pending; n++)
      if (bondlist[n][2] > 0 && (bondstore[n][REC_GOKA] < 0.0 || bondstore[n][REC_GOKB] < 0.0))
        pending = 1;
    int any = 0;
    MPI_Allreduce(&pending, &any, 1, MPI_INT, MPI_MAX, world);
    if (!any) return;
    broken_lists();
    solved.assign(nlocal, 1);
  }

  hist->pre_exchange();    // the working copy of the records back to the atoms
  tagint *tag = atom->tag;
  std::vector<EstimatorWeights> W(nlocal);
  bigint st[4] = {0, 0, 0, 0}, wstats[4];    // cells, failed cells, shared, one-sided facets
  double resid = 0.0;
  int nfmax = 0;
  std::vector<char> cut;
  std::vector<std::pair<int, int>> drop;
  auto broken = [&](int i, tagint t) {
    for (tagint b : blist[i])
      if (b == t) return true;
    return false;
  };
  for (int i = 0; i < nlocal; i++) {
    if (!solved[i]) continue;
    const auto &sh = avec->shape[i];
    const auto &faces = sh.poly.faces;
    const int nf = (int) faces.size();
    cut.assign(nf, 0);
    drop.clear();
    for (int f = 0; f < nf; f++) {
      if (faces[f].tag <= 0) continue;
      cut[f] = broken(i, faces[f].tag);
      const int k = atom->map(faces[f].tag);
      if (cut[f] || k < 0 || blist[k].empty()) continue;
      for (int l = 0; l < nf; l++)
        if (l != f && faces[l].tag > 0 && broken(k, faces[l].tag)) drop.push_back({f, l});
    }
    EstimatorInput in;
    in.cut = &cut;
    in.drop = &drop;
    // a grain with broken facets keeps an estimate only if it is well conditioned, as for
    // the least-squares forms (cond/broken)
    in.cond_max = blist[i].empty() ? condmax : MIN(condmax, condbroken);
    W[i] = estimator_weights(sh.poly, sh.h, in);
    minv[i][MI_WBROKEN] = (double) blist[i].size();
    const LDEM::Mat3 S = W[i].ok ? W[i].surface : LDEM::Mat3::Zero();
    set_surface(i, S.data());
    nfmax = MAX(nfmax, nf);
    if (!(atom->mask[i] & groupbit)) continue;
    st[0]++;
    if (!W[i].ok) st[1]++;
    st[2] += W[i].shared;
    st[3] += W[i].one_sided;
    if (W[i].ok) resid = MAX(resid, W[i].residual);
  }
  MPI_Allreduce(st, wstats, 4, MPI_LMP_BIGINT, MPI_SUM, world);
  double resid_all = 0.0;
  MPI_Allreduce(&resid, &resid_all, 1, MPI_DOUBLE, MPI_MAX, world);
  int nf_all = 0;
  MPI_Allreduce(&nfmax, &nf_all, 1, MPI_INT, MPI_MAX, world);
  if (resid_all > 1e-8)
    error->all(FLERR, "Fix fictitious-stress: a grain's estimator weights are not exact for "
               "affine fields (residual {:.3g}); its polyhedron is not closed", resid_all);

  memory->destroy(wbuf);
  memory->create(wbuf, MAX(atom->nmax, 1), 5, "fictitious-stress:wbuf");
  const int nall = nlocal + atom->nghost;
  auto set_end = [&](int i, int m, int end, const double *w) {
    const int base = end == record::END_A ? REC_GA : REC_GB;
    for (int k = 0; k < 3; k++) hist->update_atom_value(i, m, base + k, w[1 + k]);
    hist->update_atom_value(i, m, end == record::END_A ? REC_GOKA : REC_GOKB, w[4]);
  };
  comm_stage = 1;
  for (int r = 0; r < nf_all; r++) {
    for (int i = 0; i < nall; i++) wbuf[i][0] = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!solved[i]) continue;
      const auto &faces = avec->shape[i].poly.faces;
      if (r >= (int) faces.size() || faces[r].tag <= 0) continue;
      wbuf[i][0] = ubuf((tagint) faces[r].tag).d;
      for (int k = 0; k < 3; k++) wbuf[i][1 + k] = W[i].g[r](k);
      wbuf[i][4] = W[i].ok ? 1.0 : 0.0;
    }
    comm->forward_comm(this);
    for (int s = 0; s < nlocal; s++)
      for (int m = 0; m < atom->num_bond[s]; m++) {
        if (atom->bond_type[s][m] <= 0) continue;
        const tagint pt = atom->bond_atom[s][m];
        if ((tagint) ubuf(wbuf[s][0]).i == pt) set_end(s, m, record::end_of(tag[s], pt), wbuf[s]);
        const int p = atom->map(pt);
        if (p >= 0 && (tagint) ubuf(wbuf[p][0]).i == tag[s])
          set_end(s, m, record::end_of(pt, tag[s]), wbuf[p]);
      }
  }
  comm_stage = 0;
  // an end that found no face towards its partner has no weights
  if (!after_rupture)
    for (int s = 0; s < nlocal; s++)
      for (int m = 0; m < atom->num_bond[s]; m++)
        for (int idx : {(int) REC_GOKA, (int) REC_GOKB})
          if (hist->get_atom_value(s, m, idx) < 0.0) hist->update_atom_value(s, m, idx, 0.0);
  memory->destroy(wbuf);
  wbuf = nullptr;
  hist->post_neighbor();
  srow_ok = 0;    // the rows hold the weights
  qm_ok = 0;     // (slivers yes) the bonds of the grains' M

  if (comm->me == 0 && !after_rupture)
    utils::logmesg(lmp, "Fix fictitious-stress {}: estimator weights of {} grains ({} without "
                   "an estimate); {} facet sides shared, {} one-sided\n", id, wstats[0], wstats[1],
                   wstats[2], wstats[3]);
  if (after_rupture) nresolved += wstats[0];
}

/* ----------------------------------------------------------------------
   symmetric form, at a step where grains have new broken bonds (stale[]):
   those grains and their bonded neighbours (whose facets' rings may lose a
   grain) get new weights.  The energy each had under its old weights (all
   its bonds, the just-broken ones included, at the present state) minus
   its energy under the new ones is the fictitious energy the ruptures
   release (wold[], finished by compute_symmetric()).
------------------------------------------------------------------------- */

void FixFictitiousStress::resolve_after_ruptures()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  double **x = atom->x;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();

  // the energies under the old weights: pass 1 over every bond, broken or not; with
  // slivers, also the least-squares sums T, M of the old energy function's bonds (those
  // with weights at their end: a facet cut by an earlier re-solve has none), in accm
  for (int i = 0; i < nall; i++)
    for (int k = SYM_S; k < SYM_S + 9; k++) acc[i][k] = 0.0;
  if (slivers)
    for (int i = 0; i < nall; i++)
      for (int k = 0; k < NACCM; k++) accm[i][k] = 0.0;
  // (the rows and nuclei of this step's pass 1, which hold the old weights)
  double **rows = facets;
  int ns = 0;
  const double *XN = lab_nuclei(ns);
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    if (!(mask[a] & mask[b] & groupbit)) continue;
    record::order_ends(tag, a, b);
    const double *rec = bondstore[n];
    // the sums of pass 1 over this bond, whatever its state (into the pass-2 columns,
    // which pass 2 zeroes before it uses them)
    double nra[3], nrb[3];
    const double *NA, *NB;
    lsq::sym::bond_nuclei(XN, ns, a, b, rec, x[a], x[b], rot[a], rot[b], nra, nrb, NA, NB);
    lsq::sym::tally_ends(rows[n], NA, NB, rot[a], rot[b],
                         (newton || a < nlocal) ? acc[a] + SYM_S : nullptr,
                         (newton || b < nlocal) ? acc[b] + SYM_S : nullptr);
    if (slivers) {
      auto weighted = [&](int base) {
        return rec[base] != 0.0 || rec[base + 1] != 0.0 || rec[base + 2] != 0.0;
      };
      double *ta = (newton || a < nlocal) && weighted(REC_GA) ? accm[a] : nullptr;
      double *tb = (newton || b < nlocal) && weighted(REC_GB) ? accm[b] : nullptr;
      if (ta || tb) {
        lsq::sym::tally_lsq(rows[n], rec, NA, NB, rot[a], rot[b], ta, tb);
        lsq::tally_bond_m(rec, ta ? ta + 9 : nullptr, tb ? tb + 9 : nullptr);
      }
    }
  }
  if (newton) {
    comm_stage = 4;
    comm->reverse_comm(this);
    if (slivers) {
      comm_stage = 5;
      comm->reverse_comm(this);    // the old least-squares sums (accm, 18 values)
    }
  }
  comm_stage = 6;
  comm->forward_comm(this);    // the stale flags of the ghosts
  comm_stage = 0;
  broken_lists();

  // the grains to re-solve: new broken bonds, or a bonded neighbour with new ones
  solved.assign(nlocal, 0);
  wold.assign(nlocal, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (acc[i][SYM_BAD] > 0.0) {
      // a grain with split facets or partners outside the group keeps the least-squares
      // estimate (its polyhedron's faces are not all bonds with weights)
      minv[i][MI_WBROKEN] = acc[i][SYM_BROKEN];
      continue;
    }
    int s = stale[i] != 0.0;
    for (const auto &f : avec->shape[i].poly.faces) {
      if (s) break;
      if (f.tag <= 0) continue;
      const int k = atom->map(f.tag);
      s = k >= 0 && stale[k] != 0.0;
    }
    if (!s) continue;
    solved[i] = 1;
    double e[9], sl[9];
    wold[i] = shared_stress(i, acc[i] + SYM_S, rot[i], e, sl);
    // slivers yes: the old sliver energy (the slivers and bonds of the old weights)
    double Mi[9];
    if (minv[i][MI_QON] != 0.0 && lsq_inverse(accm[i] + 9, condmax, Mi))
      wold[i] += sliver_energy(i, accm[i], Mi, rot[i], nullptr);
  }
  setup_weights(1);
}

/* ----------------------------------------------------------------------
   symmetric form: a grain's sliver tensor S (3x3) into minv (zero without
   slivers)
------------------------------------------------------------------------- */

void FixFictitiousStress::set_surface(int i, const double *S)
{
  double *Mi = minv[i];
  const double v[6] = {S[0], S[4], S[8], S[1], S[2], S[5]};
  bool on = false;
  for (double x : v) on = on || x != 0.0;
  on = on && slivers;
  for (int k = 0; k < 6; k++) Mi[MI_Q + k] = on ? v[k] : 0.0;
  Mi[MI_QON] = on ? 1.0 : 0.0;
}

/* ----------------------------------------------------------------------
   symmetric form, slivers yes: M^-1 of the least-squares estimate of every
   local grain with slivers (minv's first 9 columns, MI_OK 1 where M is
   invertible within cond), from M = sum w d0 (x) d0 over the bonds whose
   first-pass sums it goes with (intact, in the group; the rows' SR_LS
   ends).  M is constant in the body frame: made again only after the
   weights change (setup_weights) or the nuclei are made again (qm_ok, the
   same on every rank), with the same terms in the same order as a sum
   made every step.
------------------------------------------------------------------------- */

void FixFictitiousStress::sliver_cache()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  double **rows = facets;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < NACCM; k++) accm[i][k] = 0.0;
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    const double *r = rows[n];
    int a = bondlist[n][0], b = bondlist[n][1];
    if (r[lsq::sym::SR_SIGN] < 0.0) std::swap(a, b);
    if (!(mask[a] & mask[b] & groupbit)) continue;
    if (r[lsq::sym::SR_STATE] != BOND_INTACT) continue;
    const int ls = (int) r[lsq::sym::SR_LS], ok = (int) r[lsq::sym::SR_OK];
    const int la = (ls & 1) && (ok & 1) && (newton || a < nlocal);
    const int lb = (ls & 2) && (ok & 2) && (newton || b < nlocal);
    if (la || lb)
      lsq::tally_bond_m(bondstore[n], la ? accm[a] + ACCM_M : nullptr,
                        lb ? accm[b] + ACCM_M : nullptr);
  }
  if (newton) {
    comm_stage = 5;
    comm->reverse_comm(this);    // M (and C, zero): 18 values per grain
    comm_stage = 0;
  }
  for (int i = 0; i < nlocal; i++) {
    double *Mi = minv[i];
    Mi[MI_OK] = Mi[MI_QON] != 0.0 && lsq_inverse(accm[i] + ACCM_M, condmax, Mi) ? 1.0 : 0.0;
  }
  qm_ok = 1;
}

/* ----------------------------------------------------------------------
   symmetric form, slivers yes: the lattice's energy missing from grain i's
   slivers (its volume tensor beyond the bonds, S in minv), W_c = 1/2 E_R
   tr(e e S) with e the grain's least-squares strain from its sum T (TL,
   LDEM::lsq layout, lab frame) and M^-1 (Mi), the strain its estimator's
   one-sided faces extrapolate with.  Its forces go through the
   least-squares vectors: Tc (if not null) = s_c R V M^-1 R^T with s_c =
   E_R sym(e S) / V.  Returns W_c.  doc/fictitious_stress.md 7, "At the
   specimen's faces".
------------------------------------------------------------------------- */

double FixFictitiousStress::sliver_energy(int i, const double *TL, const double *Mi,
                                          const double *R, double *Tc) const
{
  double wc = 0.0;
  const double V = avec->volume[i];
  const double *Q = minv[i] + MI_Q;
  const double Sb[9] = {Q[0], Q[3], Q[4], Q[3], Q[1], Q[5], Q[4], Q[5], Q[2]};
  double SL[9], G[9], e[9], es[9], sc[9];
  lsq::body_sums(TL, R, SL);
  lsq_strain(SL, Mi, G, e);
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++)
      es[3 * p + q] = e[3 * p] * Sb[q] + e[3 * p + 1] * Sb[3 + q] + e[3 * p + 2] * Sb[6 + q];
  for (int p = 0; p < 3; p++)
    for (int q = 0; q < 3; q++) {
      sc[3 * p + q] = 0.5 * E_R / V * (es[3 * p + q] + es[3 * q + p]);
      wc += 0.5 * V * e[3 * p + q] * sc[3 * p + q];
    }
  if (Tc) {
    double scl[9];
    rbsn::rotate_tensor(R, sc, scl);
    lsq_force_matrix(R, V, Mi, scl, Tc);
  }
  return wc;
}

/* ----------------------------------------------------------------------
   symmetric form, a grain with shared weights: from its sums T = sum u (x) g
   (lab (x) body; LDEM::lsq::sym) the lab strain e = sym(T R^T) / V, the
   stress sl (the axis rotated, R a) and the energy V/2 e : sl (returned)
------------------------------------------------------------------------- */

double FixFictitiousStress::shared_stress(int i, const double *T, const double *R, double *e,
                                          double *sl) const
{
  const double V = avec->volume[i], iV = 0.5 / V;
  // e = sym(T R^T) / V, the upper triangle mirrored (scalar sums: a temporary SG let the
  // compiler pair stores and loads that the processor cannot forward: 11 % of this
  // function)
  for (int p = 0; p < 3; p++)
    for (int q = p; q < 3; q++) {
      const double *tp = T + 3 * p, *tq = T + 3 * q, *rp = R + 3 * p, *rq = R + 3 * q;
      const double v = iV * (tp[0] * rq[0] + tp[1] * rq[1] + tp[2] * rq[2] + tq[0] * rp[0] +
                             tq[1] * rp[1] + tq[2] * rp[2]);
      e[3 * p + q] = v;
      e[3 * q + p] = v;
    }
  double al[3];
  rbsn::matvec(R, avec->axis[i], al);
  ti_stress(C, al, e, E_R, sl);
  double w = 0.0;
  for (int k = 0; k < 9; k++) w += 0.5 * V * e[k] * sl[k];
  return w;
}

/* ----------------------------------------------------------------------
   symmetric form: the rows of the bonds (LDEM::lsq::sym::make_row), made
   again after a neighbour build, a change of the weights or of the
   nuclei; the facets' states again after ruptures.  Local work only: the
   nuclei the rows need (refresh_nuclei, all ranks) are made before.
------------------------------------------------------------------------- */

double **FixFictitiousStress::sym_rows()
{
  double **bondstore = bond->history()->bondstore;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  const int nuc = nuc_valid && nuc_ok;
  if (!srow_ok || srow_n != nbondlist || srow_ncalls != neighbor->ncalls ||
      srow_src != bondstore || srow_nuc != nuc) {
    grow_facets();
    tagint *tag = atom->tag;
    const int nc = nuc_col();
    const int nlocal = atom->nlocal;
    for (int n = 0; n < nbondlist; n++) {
      if (bondlist[n][2] <= 0) continue;
      int a = bondlist[n][0], b = bondlist[n][1];
      const bool swapped = record::order_ends(tag, a, b);
      const double *rec = bondstore[n];
      double dA[3], dB[3];
      for (int k = 0; k < 3; k++) {
        dA[k] = nuc ? minv[a][nc + k] - rec[REC_PA + k] : 0.0;
        dB[k] = nuc ? minv[b][nc + k] - rec[REC_PB + k] : 0.0;
      }
      lsq::sym::make_row(rec, nuc ? dA : nullptr, nuc ? dB : nullptr, swapped ? -1.0 : 1.0,
                         facets[n]);
      // slivers yes: the ends whose least-squares sums the first pass makes too, the local
      // grains with slivers and every ghost (its owner decides)
      if (slivers)
        lsq::sym::set_row_lsq(rec,
                              (a >= nlocal || minv[a][MI_QON] != 0.0 ? 1 : 0) +
                                  (b >= nlocal || minv[b][MI_QON] != 0.0 ? 2 : 0),
                              facets[n]);
    }
    srow_ok = 1;
    srow_n = nbondlist;
    srow_ncalls = neighbor->ncalls;
    srow_src = bondstore;
    srow_nuc = nuc;
    srow_nbreak = bond->nbreak_local;
  } else if (srow_nbreak != bond->nbreak_local) {
    for (int n = 0; n < nbondlist; n++)
      if (bondlist[n][2] > 0) facets[n][lsq::sym::SR_STATE] = bondstore[n][REC_STATE];
    srow_nbreak = bond->nbreak_local;
  }
  return facets;
}

/* ----------------------------------------------------------------------
   symmetric form: the lab-frame nuclei of this step (local grains and
   ghosts), where the rows are made for the grains' nuclei: the bond
   style's rotations from column 9 if its loop made them for this fix this
   step, else this fix's own (the same arithmetic); nullptr where the rows
   take the records' nuclei
------------------------------------------------------------------------- */

const double *FixFictitiousStress::lab_nuclei(int &stride)
{
  if (!srow_nuc) return nullptr;
  double **rot = bond->rotations();
  if (nuc_step) {
    stride = BondRBSNAniso::NROT;
    return rot[0] + 9;
  }
  const int nall = atom->nlocal + atom->nghost;
  double **x = atom->x;
  const int nc = nuc_col();
  for (int i = 0; i < nall; i++) {
    double v[3];
    rbsn::matvec(rot[i], minv[i] + nc, v);
    for (int k = 0; k < 3; k++) xnuc[i][k] = x[i][k] + v[k];
  }
  stride = 3;
  return xnuc[0];
}

/* ----------------------------------------------------------------------
   symmetric form, pass 1 in this fix's own loop (when the bond loop did not
   make it, or the weights changed after it did): the same sums in the same
   order as BondRBSNAniso's loop
------------------------------------------------------------------------- */

void FixFictitiousStress::symmetric_pass1()
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  double **x = atom->x;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();
  refresh_nuclei();
  double **rows = sym_rows();
  int ns = 0;
  const double *XN = lab_nuclei(ns);
  const int nzero = nsym1();
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < nzero; k++) acc[i][k] = 0.0;
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    const double *r = rows[n];
    int a = bondlist[n][0], b = bondlist[n][1];
    if (r[lsq::sym::SR_SIGN] < 0.0) std::swap(a, b);
    double nra[3], nrb[3];
    const double *NA, *NB;
    lsq::sym::bond_nuclei(XN, ns, a, b, bondstore[n], x[a], x[b], rot[a], rot[b], nra, nrb, NA,
                          NB);
    lsq::sym::tally(r, mask[a] & groupbit, mask[b] & groupbit, NA, NB, rot[a], rot[b],
                    (newton || a < nlocal) ? acc[a] : nullptr,
                    (newton || b < nlocal) ? acc[b] : nullptr);
  }
  if (newton) {
    comm_stage = 2;
    comm->reverse_comm(this);    // pass 1: 11 values per grain (20 with slivers)
    comm_stage = 0;
  }
}

/* ----------------------------------------------------------------------
   symmetric form: per grain V eps = sym(sum u (x) g) (all its bonds intact
   with weights) or the least-squares estimate, sigma = (C - E_R I) : eps,
   and T, the matrix that turns a bond end's weight vector into its force
   (T = sigma, or sigma R V M^-1 R^T for least squares; lab frame)
------------------------------------------------------------------------- */

void FixFictitiousStress::compute_symmetric()
{
  grow();
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton = force->newton_bond;
  double **x = atom->x;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();
  const int frac = bond->fracture_on;

  // pass 1: V eps = sym(sum u (x) g) of every grain whose bonds all have weights; usually
  // made by bond_style rbsn/aniso in its own loop (begin_tally(), fused_ready), the same
  // sums in the same order
  if (!fused_ready) symmetric_pass1();
  else if (newton) {
    comm_stage = 2;
    comm->reverse_comm(this);    // pass 1: 11 values per grain (20 with slivers)
  }
  fused_ready = 0;

  // bonds broken since a grain's weights were made: the weights of the grain and of its
  // neighbours are re-solved with the broken facets as surface faces, and pass 1 made again
  int resolved = 0;
  if (frac) {
    int nst = 0, any = 0;
    for (int i = 0; i < nlocal; i++) {
      stale[i] = (mask[i] & groupbit) && acc[i][SYM_BROKEN] != minv[i][MI_WBROKEN];
      nst += stale[i] != 0.0;
    }
    MPI_Allreduce(&nst, &any, 1, MPI_INT, MPI_MAX, world);
    if (any) {
      resolve_after_ruptures();
      resolved = 1;
      symmetric_pass1();
      // the records were rebuilt: the pointers of this function are read again below
      bondstore = bond->history()->bondstore;
    }
  }

  // slivers yes: the grains' least-squares T came with pass 1, their M^-1 is kept (made
  // again when the weights change)
  if (slivers && !qm_ok) sliver_cache();

  // pass 2, only where needed: the least-squares sums of damaged grains (flagged in
  // ts[][TS_MODE], forwarded so that ghost ends are summed too)
  int ndamaged = 0;
  for (int i = 0; i < nlocal; i++) {
    const int dmg = (mask[i] & groupbit) && acc[i][SYM_BAD] > 0.0;
    ts[i][TS_MODE] = dmg ? 1.0 : 0.0;
    ndamaged += dmg;
  }
  int anydmg = 0;
  MPI_Allreduce(&ndamaged, &anydmg, 1, MPI_INT, MPI_MAX, world);
  if (anydmg) {
    comm_stage = 3;
    comm->forward_comm(this);    // the flags: 1 value per grain
    // (the damaged grains' sums from zero, and the ghosts', which go to their owners; the
    // other grains keep the least-squares T of pass 1)
    for (int i = 0; i < nall; i++)
      if (i >= nlocal || ts[i][TS_MODE] != 0.0)
        for (int k = SYM_S; k < NACC_SYM; k++) acc[i][k] = 0.0;
    // (from the rows and nuclei of pass 1: the same vectors u)
    double **rows = facets;
    int ns = 0;
    const double *XN = lab_nuclei(ns);
    for (int n = 0; n < nbondlist; n++) {
      if (bondlist[n][2] <= 0) continue;
      const double *r = rows[n];
      int a = bondlist[n][0], b = bondlist[n][1];
      if (r[lsq::sym::SR_SIGN] < 0.0) std::swap(a, b);
      const int la = ts[a][TS_MODE] != 0.0 && (newton || a < nlocal);
      const int lb = ts[b][TS_MODE] != 0.0 && (newton || b < nlocal);
      if (!(la || lb)) continue;
      if (!(mask[a] & mask[b] & groupbit)) continue;
      if (frac && r[lsq::sym::SR_STATE] != BOND_INTACT) continue;
      const double *rec = bondstore[n];
      double nra[3], nrb[3];
      const double *NA, *NB;
      lsq::sym::bond_nuclei(XN, ns, a, b, rec, x[a], x[b], rot[a], rot[b], nra, nrb, NA, NB);
      lsq::sym::tally_lsq(r, rec, NA, NB, rot[a], rot[b], la ? acc[a] + SYM_S : nullptr,
                          lb ? acc[b] + SYM_S : nullptr);
      lsq::tally_bond_m(rec, la ? acc[a] + SYM_S + 9 : nullptr, lb ? acc[b] + SYM_S + 9 : nullptr);
    }
    if (newton) {
      comm_stage = 4;
      comm->reverse_comm(this);    // pass 2: 18 values per grain
    }
  }
  comm_stage = 0;

  bigint skipped = 0, lsq = 0;
  elocal = 0.0;
  double erel = 0.0;    // energy released by this step's re-solves (old minus new)
  for (int i = 0; i < nlocal; i++) {
    double *T = ts[i];
    for (int k = 0; k < NTS_FWD; k++) T[k] = 0.0;
    for (int k = 0; k < 6; k++) sf[i][k] = 0.0;
    if (!(mask[i] & groupbit)) {
      T[TS_MODE] = EST_OUT;
      continue;
    }
    if (resolved && solved[i]) erel += wold[i];
    const double *A = acc[i];
    const double V = avec->volume[i];
    const double *R = rot[i];
    double e[9], s[9], sl[9], Mi[9], wi;
    int est = EST_SHARED;
    if (A[SYM_BAD] > 0.0) {
      est = EST_LSQ;
      const double cmax = A[SYM_BROKEN] > 0.0 ? MIN(condmax, condbroken) : condmax;
      const double *TL = A + SYM_S, *ML = A + SYM_S + 9;
      if (!lsq_inverse(ML, cmax, Mi)) {
        skipped++;
        continue;
      }
      lsq++;
      double SL[9], G[9];
      lsq::body_sums(TL, R, SL);
      lsq_strain(SL, Mi, G, e);
      ti_stress(C, avec->axis[i], e, E_R, s);
      rbsn::rotate_tensor(R, s, sl);
      wi = 0.0;
      for (int k = 0; k < 9; k++) wi += 0.5 * V * e[k] * s[k];
    } else {
      wi = shared_stress(i, A + SYM_SG, R, e, sl);
      if (minv[i][MI_QON] != 0.0 && minv[i][MI_OK] != 0.0) {
        // slivers yes: the lattice's energy of the grain's slivers (sliver_energy), from
        // pass 1's least-squares T and the kept M^-1 (none where M is not invertible
        // within cond)
        wi += sliver_energy(i, A + SYM_S, minv[i], R, tsc[i]);
        est = EST_SURF;
        times_rotation(tsc[i], R);    // for the body-frame least-squares vectors
      }
    }
    elocal += wi;
    if (resolved && solved[i]) erel -= wi;
    // the fictitious stress in the lab frame (sf: the facet tractions of the rupture
    // check), and T = sigma (lab), or sigma R V M^-1 R^T for least squares, times R: the
    // force pass applies it to the body-frame weights
    to_voigt(sl, sf[i]);
    if (est == EST_SHARED || est == EST_SURF) {
      for (int k = 0; k < 9; k++) T[k] = sl[k];
    } else
      lsq_force_matrix(R, V, Mi, sl, T);
    times_rotation(T, R);
    T[TS_MODE] = est;
  }
  nskipped = skipped;
  nlsq = lsq;
  if (resolved) {
    double all = 0.0;
    MPI_Allreduce(&erel, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    ereleased += all;
  }
  fwd_sigma = frac;
  comm->forward_comm(this);    // ts: 10 values per grain (+ 6 of sf with fracture)
  // the positions and nuclei for the force pass
  int ns = 0;
  const double *XN = lab_nuclei(ns);
  for (int i = 0; i < nall; i++) {
    double *T = ts[i];
    for (int k = 0; k < 3; k++) {
      T[TS_X + k] = x[i][k];
      T[TS_NUC + k] = XN ? XN[(bigint) ns * i + k] : 0.0;
    }
  }
}

/* ----------------------------------------------------------------------
   symmetric form, the force pass in this fix's own loop (where the bond
   style's springs were made in its loop already): each bond's two force
   pairs (LDEM::lsq::sym::force_pair) from the grains' T' and the bond's row
------------------------------------------------------------------------- */

template <int NEWTON, int VFLAG, int FRAC> void FixFictitiousStress::apply_symmetric()
{
  using namespace lsq::sym;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();
  double **f = atom->f;
  double **torque = atom->torque;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  double **rows = facets;    // this step's (sym_rows)
  constexpr int PREFETCH = 6;
  if (nbondlist == 0) return;
  const int nuc = srow_nuc;
  // the per-grain rows by index arithmetic (contiguous arrays), as in apply_forces: ts
  // holds each grain's T', estimator, position and nucleus
  const rbsn::Rows<double> FF{f[0], 3}, TQ{torque[0], 3};
  const rbsn::Rows<const double> TS{ts[0], NTS}, SF{sf[0], 6}, RM{rot[0], BondRBSNAniso::NROT};

  for (int n = 0; n < nbondlist; n++) {
    if (n + PREFETCH < nbondlist) {
      const int *bp = bondlist[n + PREFETCH];
      for (int e = 0; e < 2; e++) {
        const int j = bp[e];
        TS.prefetch(j);
        FF.prefetch<1>(j);
        TQ.prefetch<1>(j);
      }
      __builtin_prefetch(rows[n + PREFETCH]);
      __builtin_prefetch(rows[n + PREFETCH] + 8);
    }
    if (bondlist[n][2] <= 0) continue;
    const double *r = rows[n];
    int a = bondlist[n][0], b = bondlist[n][1];
    if (r[SR_SIGN] < 0.0) std::swap(a, b);    // a: the record's A
    const double *Ta = TS(a), *Tb = TS(b);
    if (Ta[TS_MODE] < 0.0 || Tb[TS_MODE] < 0.0) continue;    // a grain outside the group
    if (FRAC && r[SR_STATE] != BOND_INTACT) continue;
    double F1[3], F2[3], F[3], tA[3], tB[3];
    force_pair(r, bondstore[n], Ta, Tb, tsc ? tsc[0] + 9 * (bigint) a : nullptr,
               tsc ? tsc[0] + 9 * (bigint) b : nullptr, F1, F2);
    // rupture on the total facet force, with the facet's share of the fictitious stress
    // A (sigma_A + sigma_B)/2 . n (F also carries the neighbouring facets' interpolation).
    // A facet that fails keeps its forces of this step, springs and fictitious: this
    // step's energy function includes it (the weights are re-solved at the next step)
    if (FRAC) {
      const double *rec = bondstore[n];
      double nl[3], Fc[3];
      rbsn::matvec(RM(a), rec + REC_N, nl);
      facet_share(SF(a), SF(b), rec[REC_AREA], nl, Fc);
      bond->check_deferred(n, a, b, Fc);
    }
    // torques: F1 at B's nucleus, F2 at A's (levers and products before the stores)
    const double *xa = Ta + TS_X, *xb = Tb + TS_X;
    double nra[3], nrb[3];
    const double *NA, *NB;
    bond_nuclei(nuc ? ts[0] + TS_NUC : nullptr, NTS, a, b, bondstore[n], xa, xb, RM(a), RM(b),
                nra, nrb, NA, NB);
    pair_loads(F1, F2, xa, xb, NA, NB, F, tA, tB);
    if (NEWTON || a < nlocal) {
      double *fa = FF(a), *ta = TQ(a);
      for (int k = 0; k < 3; k++) fa[k] += F[k];
      for (int k = 0; k < 3; k++) ta[k] += tA[k];
    }
    if (NEWTON || b < nlocal) {
      double *fb = FF(b), *tb = TQ(b);
      for (int k = 0; k < 3; k++) fb[k] -= F[k];
      for (int k = 0; k < 3; k++) tb[k] += tB[k];
    }
    if (VFLAG) {
      const double fr = (NEWTON || (a < nlocal && b < nlocal)) ? 1.0 : 0.5;
      const double d[3] = {xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]};
      virial[0] += fr * d[0] * F[0];
      virial[1] += fr * d[1] * F[1];
      virial[2] += fr * d[2] * F[2];
      virial[3] += fr * d[0] * F[1];
      virial[4] += fr * d[0] * F[2];
      virial[5] += fr * d[1] * F[2];
    }
  }
}

void FixFictitiousStress::tally_symmetric(double **S)
{
  using namespace lsq::sym;
  double **x = atom->x;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_bond;
  double **bondstore = bond->history()->bondstore;
  double **rot = bond->rotations();
  // the rows and nuclei of the last force evaluation (the stresses' and T's)
  double **rows = sym_rows();
  const int nc = nuc_col();
  double F1[3], F2[3], NA[3], NB[3];
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    const double *r = rows[n];
    int a = bondlist[n][0], b = bondlist[n][1];
    if (r[SR_SIGN] < 0.0) std::swap(a, b);
    if (!(mask[a] & mask[b] & groupbit)) continue;
    if (bondstore[n][REC_STATE] != BOND_INTACT) continue;
    lsq::sym::force_pair(r, bondstore[n], ts[a], ts[b], tsc ? tsc[a] : nullptr,
                         tsc ? tsc[b] : nullptr, F1, F2);
    if (srow_nuc) {
      rbsn::matvec(rot[a], minv[a] + nc, NA);
      rbsn::matvec(rot[b], minv[b] + nc, NB);
      for (int k = 0; k < 3; k++) {
        NA[k] += x[a][k];
        NB[k] += x[b][k];
      }
    } else
      record_nuclei(bondstore[n], x[a], x[b], rot[a], rot[b], NA, NB);
    if (newton || a < nlocal) {
      rbsn::love_weber_tally(S[a], 1.0, F1, NB, x[a]);
      rbsn::love_weber_tally(S[a], -1.0, F2, NA, x[a]);
    }
    if (newton || b < nlocal) {
      rbsn::love_weber_tally(S[b], -1.0, F1, NB, x[b]);
      rbsn::love_weber_tally(S[b], 1.0, F2, NA, x[b]);
    }
  }
}

/* ----------------------------------------------------------------------
   fictitious facet force on A (B gets -F) and its point of application
------------------------------------------------------------------------- */

template <int MODE>
void FixFictitiousStress::facet_force(int n, int a, int b, double *F, double *pm) const
{
  double **x = atom->x;
  double **rot = bond->rotations();
  const double *rec = bond->history()->bondstore[n];
  const double *Sa = sf[a], *Sb = sf[b];
  double nl[3];
  lsq::facet_point_normal(rec, x[a], x[b], rot[a], rot[b], pm, nl);
  auto sdot = [](const double *S, const double *v, double *out) {
    out[0] = S[0] * v[0] + S[3] * v[1] + S[4] * v[2];
    out[1] = S[3] * v[0] + S[1] * v[1] + S[5] * v[2];
    out[2] = S[4] * v[0] + S[5] * v[1] + S[2] * v[2];
  };
  if (MODE == FORCE_LEVER) {
    // levers from the nuclei to the facet centroid
    double la[3], lb[3], va[3], vb[3], fa[3], fb[3];
    for (int k = 0; k < 3; k++) {
      va[k] = rec[REC_ARMA + k] - rec[REC_PA + k];
      vb[k] = rec[REC_ARMB + k] - rec[REC_PB + k];
    }
    rbsn::matvec(rot[a], va, la);
    rbsn::matvec(rot[b], vb, lb);
    sdot(Sa, la, fa);
    sdot(Sb, lb, fb);
    const double w = rec[REC_KA];    // A/h
    for (int k = 0; k < 3; k++) F[k] = w * (fa[k] - fb[k]);
    return;
  }
  double fa[3], fb[3];
  sdot(Sa, nl, fa);
  sdot(Sb, nl, fb);
  if (MODE == FORCE_COMPACT) {
    // The normal derivative of the displacement at the facet is the nucleus jump D/h - n
    // (the Voronoi nucleus segment is normal to the facet: a two-point gradient, exact for
    // affine fields and second-order at the facet midpoint). Each grain's traction keeps
    // its estimate's tangential part and replaces the normal part G n by the jump:
    //   t_X = sigma_X n + (C_X - E_R I) : sym(delta_X n) . n,  delta_X = D/h - n - G_X n
    const double *ga = gl[a], *gb = gl[b];
    double NA[3], NB[3], nb[3], D[3];
    rbsn::matvec(rot[a], rec + REC_PA, NA);
    rbsn::matvec(rot[b], rec + REC_PB, NB);
    rbsn::matvec(rot[b], rec + REC_NB, nb);
    const double ih = 1.0 / rec[REC_H];
    for (int k = 0; k < 3; k++) D[k] = ih * ((x[b][k] + NB[k]) - (x[a][k] + NA[k]));
    double d[3], t[3];
    if (ga[GL_OK] != 0.0) {
      for (int k = 0; k < 3; k++)
        d[k] = D[k] - nl[k] - (ga[3 * k] * nl[0] + ga[3 * k + 1] * nl[1] + ga[3 * k + 2] * nl[2]);
      ti_acoustic(C, ga + GL_AXIS, nl, d, E_R, t);
      for (int k = 0; k < 3; k++) fa[k] += t[k];
    }
    if (gb[GL_OK] != 0.0) {
      for (int k = 0; k < 3; k++)
        d[k] = D[k] - nb[k] - (gb[3 * k] * nb[0] + gb[3 * k + 1] * nb[1] + gb[3 * k + 2] * nb[2]);
      ti_acoustic(C, gb + GL_AXIS, nb, d, E_R, t);
      for (int k = 0; k < 3; k++) fb[k] += t[k];
    }
  }
  const double half_area = 0.5 * rec[REC_AREA];
  for (int k = 0; k < 3; k++) F[k] = half_area * (fa[k] + fb[k]);
}

template <int NEWTON, int MODE, int VFLAG, int FRAC>
void FixFictitiousStress::apply_forces()
{
  double **bondstore = bond->history()->bondstore;
  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  double F[3], pm[3];

  // force average after a fused tally: the bond loop left the facet point and area vector
  // of every bond this fix acts on (sign 0: not one of them), oriented from the bond
  // list's first grain, so that this pass reads neither the records, nor the rotations,
  // nor the IDs (F is the force on a, whichever end of the record a is)
  double **facet = (MODE == FORCE_AVERAGE && fused_facets) ? facets : nullptr;
  fused_facets = 0;
  if (nbondlist == 0) return;
  // the per-grain rows by index arithmetic (LAMMPS' per-atom arrays are contiguous): no
  // load of a row pointer before each scattered access
  const rbsn::Rows<double> X{x[0], 3}, FF{f[0], 3}, TQ{torque[0], 3};
  const rbsn::Rows<const double> SF{sf[0], 6};
  constexpr int PREFETCH = 6, PREFETCH_FACET = 16;
  for (int n = 0; n < nbondlist; n++) {
    if (facet && n + PREFETCH < nbondlist) {
      // the facet rows further ahead: a stream, but the scattered grain rows below keep
      // the hardware's stream prefetch from running far enough
      if (n + PREFETCH_FACET < nbondlist) __builtin_prefetch(facet[n + PREFETCH_FACET]);
      // as in the bond loop: the grains' rows a few bonds ahead
      const int *bp = bondlist[n + PREFETCH];
      for (int e = 0; e < 2; e++) {
        const int j = bp[e];
        SF.prefetch(j);
        X.prefetch(j);
        FF.prefetch<1>(j);
        TQ.prefetch<1>(j);
      }
    }
    int a = bondlist[n][0], b = bondlist[n][1];
    if (facet) {
      const double *fc = facet[n];
      const double sg = fc[lsq::FACET_SIGN];
      if (sg == 0.0) continue;
      const double *hn = fc + lsq::FACET_HN, *Sa = SF(a), *Sb = SF(b);
      for (int k = 0; k < 3; k++) pm[k] = fc[lsq::FACET_P + k];
      const double S[6] = {Sa[0] + Sb[0], Sa[1] + Sb[1], Sa[2] + Sb[2],
                           Sa[3] + Sb[3], Sa[4] + Sb[4], Sa[5] + Sb[5]};
      F[0] = S[0] * hn[0] + S[3] * hn[1] + S[4] * hn[2];
      F[1] = S[3] * hn[0] + S[1] * hn[1] + S[5] * hn[2];
      F[2] = S[4] * hn[0] + S[5] * hn[1] + S[2] * hn[2];
      // rupture on the total facet force (on A: the record's first end); a failed facet
      // gets no fictitious force
      if (FRAC) {
        const double FA[3] = {sg * F[0], sg * F[1], sg * F[2]};
        const double hA[3] = {sg * hn[0], sg * hn[1], sg * hn[2]};
        if (sg > 0.0 ? bond->check_deferred(n, a, b, FA, hA) != BOND_INTACT
                     : bond->check_deferred(n, b, a, FA, hA) != BOND_INTACT)
          continue;
      }
    } else {
      if (bondlist[n][2] <= 0) continue;
      if (!(mask[a] & mask[b] & groupbit)) continue;
      if (FRAC && bondstore[n][REC_STATE] != BOND_INTACT) continue;
      record::order_ends(tag, a, b);
      facet_force<MODE>(n, a, b, F, pm);
      // rupture on the total facet force; a failed facet gets no fictitious force
      if (FRAC && bond->check_deferred(n, a, b, F) != BOND_INTACT) continue;
    }
    // levers and torques first, then the stores: f and torque alias nothing read here,
    // but the compiler cannot know it and would reload after each store
    const double *xa = X(a), *xb = X(b);
    const double la[3] = {pm[0] - xa[0], pm[1] - xa[1], pm[2] - xa[2]};
    const double lb[3] = {pm[0] - xb[0], pm[1] - xb[1], pm[2] - xb[2]};
    double ca[3], cb[3];
    rbsn::cross(la, F, ca);
    rbsn::cross(lb, F, cb);
    if (NEWTON || a < nlocal) {
      double *fa = FF(a), *ta = TQ(a);
      for (int k = 0; k < 3; k++) fa[k] += F[k];
      for (int k = 0; k < 3; k++) ta[k] += ca[k];
    }
    if (NEWTON || b < nlocal) {
      double *fb = FF(b), *tb = TQ(b);
      for (int k = 0; k < 3; k++) fb[k] -= F[k];
      for (int k = 0; k < 3; k++) tb[k] -= cb[k];
    }
    if (VFLAG) {
      const double fr = (NEWTON || (a < nlocal && b < nlocal)) ? 1.0 : 0.5;
      const double d[3] = {x[a][0] - x[b][0], x[a][1] - x[b][1], x[a][2] - x[b][2]};
      virial[0] += fr * d[0] * F[0];
      virial[1] += fr * d[1] * F[1];
      virial[2] += fr * d[2] * F[2];
      virial[3] += fr * d[0] * F[1];
      virial[4] += fr * d[0] * F[2];
      virial[5] += fr * d[1] * F[2];
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixFictitiousStress::grain_stress_tally(double **S)
{
  if (fmode == FORCE_SYMMETRIC) tally_symmetric(S);
  else if (fmode == FORCE_COMPACT) tally<FORCE_COMPACT>(S);
  else if (fmode == FORCE_LEVER) tally<FORCE_LEVER>(S);
  else tally<FORCE_AVERAGE>(S);
}

template <int MODE> void FixFictitiousStress::tally(double **S)
{
  tagint *tag = atom->tag;
  double **x = atom->x;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_bond;
  double **bondstore = bond->history()->bondstore;
  double F[3], pm[3];
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    if (!(mask[bondlist[n][0]] & mask[bondlist[n][1]] & groupbit)) continue;
    if (bondstore[n][REC_STATE] != BOND_INTACT) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    facet_force<MODE>(n, a, b, F, pm);
    if (newton || a < nlocal) rbsn::love_weber_tally(S[a], 1.0, F, pm, x[a]);
    if (newton || b < nlocal) rbsn::love_weber_tally(S[b], -1.0, F, pm, x[b]);
  }
}

/* ---------------------------------------------------------------------- */

double FixFictitiousStress::compute_scalar()
{
  double e = 0.0;
  MPI_Allreduce(&elocal, &e, 1, MPI_DOUBLE, MPI_SUM, world);
  return e;
}

double FixFictitiousStress::compute_vector(int k)
{
  if (k == 2) return check_ratio;
  if (k == 3) return check_dtc;
  if (k == 4) return ereleased;
  if (k == 5) return (double) nresolved;
  // this rank's counts of the last step, summed only when asked for
  bigint mine = k == 0 ? nskipped : nlsq, all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return (double) all;
}

int FixFictitiousStress::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                           int * /*pbc*/)
{
  int m = 0;
  if (comm_stage == 1) {
    for (int i = 0; i < n; i++)
      for (int k = 0; k < 5; k++) buf[m++] = wbuf[list[i]][k];
    return m;
  }
  if (comm_stage == 3) {
    for (int i = 0; i < n; i++) buf[m++] = ts[list[i]][TS_MODE];
    return m;
  }
  if (comm_stage == 6) {
    for (int i = 0; i < n; i++) buf[m++] = stale[list[i]];
    return m;
  }
  if (comm_stage == 9) {
    for (int i = 0; i < n; i++)
      for (int k = 0; k < 3; k++) buf[m++] = minv[list[i]][nuc_col() + k];
    return m;
  }
  if (comm_stage == 8) {
    for (int i = 0; i < n; i++) {
      const auto &l = blist[list[i]];
      for (int k = comm_round * NSLICE; k < (comm_round + 1) * NSLICE; k++)
        buf[m++] = ubuf(k < (int) l.size() ? l[k] : (tagint) 0).d;
    }
    return m;
  }
  if (fmode == FORCE_SYMMETRIC) {
    for (int i = 0; i < n; i++)
      for (int k = 0; k < NTS_FWD; k++) buf[m++] = ts[list[i]][k];
    if (tsc)
      for (int i = 0; i < n; i++)
        for (int k = 0; k < 9; k++) buf[m++] = tsc[list[i]][k];
    if (fwd_sigma)
      for (int i = 0; i < n; i++)
        for (int k = 0; k < 6; k++) buf[m++] = sf[list[i]][k];
    return m;
  }
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = sf[list[i]][k];
  if (fmode == FORCE_COMPACT)
    for (int i = 0; i < n; i++)
      for (int k = 0; k < NGL; k++) buf[m++] = gl[list[i]][k];
  return m;
}

void FixFictitiousStress::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  if (comm_stage == 1) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < 5; k++) wbuf[i][k] = buf[m++];
    return;
  }
  if (comm_stage == 3) {
    for (int i = first; i < first + n; i++) ts[i][TS_MODE] = buf[m++];
    return;
  }
  if (comm_stage == 6) {
    for (int i = first; i < first + n; i++) stale[i] = buf[m++];
    return;
  }
  if (comm_stage == 9) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < 3; k++) minv[i][nuc_col() + k] = buf[m++];
    return;
  }
  if (comm_stage == 8) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < NSLICE; k++) {
        const tagint t = (tagint) ubuf(buf[m++]).i;
        if (t > 0) blist[i].push_back(t);
      }
    return;
  }
  if (fmode == FORCE_SYMMETRIC) {
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < NTS_FWD; k++) ts[i][k] = buf[m++];
    if (tsc)
      for (int i = first; i < first + n; i++)
        for (int k = 0; k < 9; k++) tsc[i][k] = buf[m++];
    if (fwd_sigma)
      for (int i = first; i < first + n; i++)
        for (int k = 0; k < 6; k++) sf[i][k] = buf[m++];
    return;
  }
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) sf[i][k] = buf[m++];
  if (fmode == FORCE_COMPACT)
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < NGL; k++) gl[i][k] = buf[m++];
}

// the accumulator values a reverse communication carries: the least-squares forms' S and
// broken bonds (stage 0) or M (stage 5); the symmetric form's pass 1 (stage 2) or pass 2
// (stage 4)
void FixFictitiousStress::reverse_range(int &k0, int &k1) const
{
  k0 = 0;
  k1 = NACC;
  if (comm_stage == 5) {
    k1 = NACCM;    // in accm
  } else if (comm_stage == 2) {
    k1 = nsym1();
  } else if (comm_stage == 4) {
    k0 = SYM_S;
    k1 = NACC_SYM;
  } else if (comm_stage == 10) {
    k1 = 4;    // in accm. compute_nuclei: a partner's ID and the nucleus offset of its record
  }
}

int FixFictitiousStress::pack_reverse_comm(int n, int first, double *buf)
{
  int k0, k1, m = 0;
  if (comm_stage == 7) {
    for (int i = first; i < first + n; i++) {
      const auto &l = blist[i];
      for (int k = comm_round * NSLICE; k < (comm_round + 1) * NSLICE; k++)
        buf[m++] = ubuf(k < (int) l.size() ? l[k] : (tagint) 0).d;
    }
    return m;
  }
  reverse_range(k0, k1);
  double **A = reverse_array();
  for (int i = first; i < first + n; i++)
    for (int k = k0; k < k1; k++) buf[m++] = A[i][k];
  return m;
}

void FixFictitiousStress::unpack_reverse_comm(int n, int *list, double *buf)
{
  if (comm_stage == 7) {
    int m = 0;
    for (int i = 0; i < n; i++)
      for (int k = 0; k < NSLICE; k++) {
        const tagint t = (tagint) ubuf(buf[m++]).i;
        if (t > 0) blist[list[i]].push_back(t);
      }
    return;
  }
  int k0, k1;
  reverse_range(k0, k1);
  int m = 0;
  if (comm_stage == 10) {
    // the record of the partner with the smallest ID, as compute_nuclei chooses it
    for (int i = 0; i < n; i++, m += 4)
      if (buf[m] >= 0.0) nucleus_candidate(accm[list[i]], buf[m], buf + m + 1);
    return;
  }
  double **A = reverse_array();
  for (int i = 0; i < n; i++)
    for (int k = k0; k < k1; k++) A[list[i]][k] += buf[m++];
}

double FixFictitiousStress::memory_usage()
{
  return (double) nmax *
      (nacc + 6 + (fmode == FORCE_COMPACT ? NGL : 0) + (fmode == FORCE_SYMMETRIC ? NTS : 0) +
       NMI + (fmode != FORCE_SYMMETRIC ? 1 : 3) + NACCM + (tsc ? 9 : 0)) *
      sizeof(double) +
      (double) maxfacets * (fmode == FORCE_SYMMETRIC ? nsrow() : lsq::NFACET) *
      sizeof(double);
}

/* ----------------------------------------------------------------------
   the least-squares forms' M^-1 cache moves with its grain
------------------------------------------------------------------------- */

void FixFictitiousStress::grow_arrays(int n)
{
  memory->grow(minv, n, NMI, "fictitious-stress:minv");
}

void FixFictitiousStress::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < NMI; k++) minv[j][k] = minv[i][k];
}

int FixFictitiousStress::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NMI; k++) buf[k] = minv[i][k];
  return NMI;
}

int FixFictitiousStress::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NMI; k++) minv[nlocal][k] = buf[k];
  return NMI;
}
