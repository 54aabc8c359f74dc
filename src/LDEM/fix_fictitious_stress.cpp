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
#include "update.h"

#include "ldem_rbsn.h"
#include "ldem_record.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace LDEM;

// per grain: the estimator sums S (9) and M (9), and the number of broken bonds
static constexpr int ACC_BROKEN = 18, NACC = 19;
// facet-force forms (fix argument 'force')
enum { FORCE_AVERAGE = 0, FORCE_LEVER = 1, FORCE_COMPACT = 2 };
// per grain, compact form: lab-frame G (9), lab-frame axis (3), has-estimate flag (1)
static constexpr int GL_AXIS = 9, GL_OK = 12, NGL = 13;

/* ----------------------------------------------------------------------
   fix ID group fictitious-stress E1 E2 G12 nu12 nu23 keyword value ...
     axis ax ay az           isotropy-plane normal for all grains (lab frame)
     force average|compact|lever   facet force from the two grains' stresses
     cond C                  largest condition number of a grain's estimator
     cond/broken C           the same for a grain with broken bonds (default 25)
------------------------------------------------------------------------- */

FixFictitiousStress::FixFictitiousStress(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), E_R(0.0), fmode(FORCE_AVERAGE), condmax(1e8), condbroken(25.0), nmax(0),
    acc(nullptr), sf(nullptr), gl(nullptr), nskipped(0), avec(nullptr), bond(nullptr)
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
      if (strcmp(arg[iarg + 1], "average") == 0)
        fmode = FORCE_AVERAGE;
      else if (strcmp(arg[iarg + 1], "compact") == 0)
        fmode = FORCE_COMPACT;
      else if (strcmp(arg[iarg + 1], "lever") == 0)
        fmode = FORCE_LEVER;
      else
        error->all(FLERR,
                   "Fix fictitious-stress force must be 'average', 'compact' or 'lever', not {}",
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
    } else
      error->all(FLERR, "Unknown fix fictitious-stress keyword {}", arg[iarg]);
  }

  scalar_flag = 1;
  extscalar = 0;
  global_freq = 1;
  virial_global_flag = virial_peratom_flag = 1;
  thermo_virial = 1;
  comm_forward = fmode == FORCE_COMPACT ? 6 + NGL : 6;
  comm_reverse = NACC;

  if (comm->me == 0 && ti_nu12_fraction(ti) > 0.95)
    error->warning(FLERR,
                   "Fix fictitious-stress: nu12 = {} is {:.3f} of its positive-definite limit; "
                   "the stiffness is nearly singular (see the doc page on extreme cases)",
                   ti.nu12, ti_nu12_fraction(ti));
}

/* ---------------------------------------------------------------------- */

FixFictitiousStress::~FixFictitiousStress()
{
  memory->destroy(acc);
  memory->destroy(sf);
  memory->destroy(gl);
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
  if (bond->fracture_on) bond->defer_groupbit = groupbit;
  if (comm->me == 0) {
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
    memory->destroy(sf);
    memory->destroy(gl);
    memory->create(acc, nmax, NACC, "fictitious-stress:acc");
    memory->create(sf, nmax, 6, "fictitious-stress:sf");
    if (fmode == FORCE_COMPACT) memory->create(gl, nmax, NGL, "fictitious-stress:gl");
  }
}

void FixFictitiousStress::setup_pre_reverse(int eflag, int vflag)
{
  pre_reverse(eflag, vflag);
}

void FixFictitiousStress::pre_reverse(int /*eflag*/, int vflag)
{
  v_init(vflag);
  bond->ensure_records();
  compute_strain_and_stress();
  const int newton = force->newton_bond;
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
    const double w = rec[REC_KA];    // A/h
    double NA[3], NB[3], D[3];
    rbsn::matvec(rot[a], rec + REC_PA, NA);
    rbsn::matvec(rot[b], rec + REC_PB, NB);
    for (int k = 0; k < 3; k++) D[k] = (x[b][k] + NB[k]) - (x[a][k] + NA[k]);
    const double h = rec[REC_H];
    if (newton || a < nlocal) {
      // A's frame: reference offset h n, current R_A^T D
      const double *Ra = rot[a];
      double d0[3], u[3];
      for (int k = 0; k < 3; k++) {
        d0[k] = h * rec[REC_N + k];
        u[k] = Ra[k] * D[0] + Ra[3 + k] * D[1] + Ra[6 + k] * D[2] - d0[k];
      }
      double *s = acc[a];
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          s[3 * p + q] += w * u[p] * d0[q];
          s[9 + 3 * p + q] += w * d0[p] * d0[q];
        }
    }
    if (newton || b < nlocal) {
      // B's frame: reference offset -h n_B, current -R_B^T D
      const double *Rb = rot[b];
      double d0[3], u[3];
      for (int k = 0; k < 3; k++) {
        d0[k] = -h * rec[REC_NB + k];
        u[k] = -(Rb[k] * D[0] + Rb[3 + k] * D[1] + Rb[6 + k] * D[2]) - d0[k];
      }
      double *s = acc[b];
      for (int p = 0; p < 3; p++)
        for (int q = 0; q < 3; q++) {
          s[3 * p + q] += w * u[p] * d0[q];
          s[9 + 3 * p + q] += w * d0[p] * d0[q];
        }
    }
  }
  if (newton) {
    comm->reverse_comm(this);    // acc: NACC values per grain
  }

  bigint skipped = 0;
  const int compact = fmode == FORCE_COMPACT;
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 6; k++) sf[i][k] = 0.0;
    if (compact) gl[i][GL_OK] = 0.0;
    if (!(atom->mask[i] & groupbit)) continue;
    // M^-1 by cofactors; Frobenius condition number (an upper bound of the 2-norm one)
    const double *S = acc[i], *M = acc[i] + 9;
    double Mi[9];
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
    // a grain that lost bonds must keep a well-conditioned estimate (cond/broken): an
    // estimate from a few nearly coplanar bonds amplifies the noise of a damaged grain
    const double cmax = acc[i][ACC_BROKEN] > 0.0 ? MIN(condmax, condbroken) : condmax;
    if (!(det > 0.0) || nM * nMi > cmax * cmax * det * det) {
      skipped++;
      continue;
    }
    const double idet = 1.0 / det;
    for (int k = 0; k < 9; k++) Mi[k] *= idet;
    double G[9];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++)
        G[3 * p + q] = S[3 * p] * Mi[q] + S[3 * p + 1] * Mi[3 + q] + S[3 * p + 2] * Mi[6 + q];
    double e[9], s[9];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) e[3 * p + q] = 0.5 * (G[3 * p + q] + G[3 * q + p]);
    ti_stress(C, avec->axis[i], e, E_R, s);
    // to the lab frame: R s R^T
    const double *R = rot[i];
    double sl[9];
    rbsn::rotate_tensor(R, s, sl);
    sf[i][0] = sl[0];
    sf[i][1] = sl[4];
    sf[i][2] = sl[8];
    sf[i][3] = sl[1];
    sf[i][4] = sl[2];
    sf[i][5] = sl[5];
    if (compact) {
      // lab-frame gradient R G R^T and axis R a: the facets correct the normal part of G
      double *g = gl[i];
      rbsn::rotate_tensor(R, G, g);
      rbsn::matvec(R, avec->axis[i], g + GL_AXIS);
      g[GL_OK] = 1.0;
    }
  }
  MPI_Allreduce(&skipped, &nskipped, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  comm->forward_comm(this);    // sf: 6 values per grain (+ gl: 13 with force compact)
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
  double armA[3], armB[3];
  rbsn::matvec(rot[a], rec + REC_ARMA, armA);
  rbsn::matvec(rot[b], rec + REC_ARMB, armB);
  for (int k = 0; k < 3; k++) pm[k] = 0.5 * (x[a][k] + armA[k] + x[b][k] + armB[k]);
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
  double nl[3], fa[3], fb[3];
  rbsn::matvec(rot[a], rec + REC_N, nl);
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
  double F[3], pm[3], l[3], c[3];

  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    if (!(mask[bondlist[n][0]] & mask[bondlist[n][1]] & groupbit)) continue;
    if (FRAC && bondstore[n][REC_STATE] != BOND_INTACT) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    facet_force<MODE>(n, a, b, F, pm);
    // rupture on the total facet force; a failed facet gets no fictitious force
    if (FRAC && bond->check_deferred(n, a, b, F) != BOND_INTACT) continue;
    if (NEWTON || a < nlocal) {
      for (int k = 0; k < 3; k++) {
        f[a][k] += F[k];
        l[k] = pm[k] - x[a][k];
      }
      rbsn::cross(l, F, c);
      for (int k = 0; k < 3; k++) torque[a][k] += c[k];
    }
    if (NEWTON || b < nlocal) {
      for (int k = 0; k < 3; k++) {
        f[b][k] -= F[k];
        l[k] = pm[k] - x[b][k];
      }
      rbsn::cross(l, F, c);
      for (int k = 0; k < 3; k++) torque[b][k] -= c[k];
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
  if (fmode == FORCE_COMPACT) tally<FORCE_COMPACT>(S);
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
  return (double) nskipped;
}

int FixFictitiousStress::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                           int * /*pbc*/)
{
  int m = 0;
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
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) sf[i][k] = buf[m++];
  if (fmode == FORCE_COMPACT)
    for (int i = first; i < first + n; i++)
      for (int k = 0; k < NGL; k++) gl[i][k] = buf[m++];
}

int FixFictitiousStress::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < NACC; k++) buf[m++] = acc[i][k];
  return m;
}

void FixFictitiousStress::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < NACC; k++) acc[list[i]][k] += buf[m++];
}

double FixFictitiousStress::memory_usage()
{
  return (double) nmax * (NACC + 6 + (fmode == FORCE_COMPACT ? NGL : 0)) * sizeof(double);
}
