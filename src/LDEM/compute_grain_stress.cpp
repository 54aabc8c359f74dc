/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   compute grain-stress (see compute_grain_stress.h)
------------------------------------------------------------------------- */

#include "compute_grain_stress.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "error.h"
#include "fix_fictitious_stress.h"
#include "modify.h"
#include "force.h"
#include "math_const.h"
#include "memory.h"
#include "update.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

enum { NCOL = 9, NCOL_CLEAVAGE = 12 };

/* ----------------------------------------------------------------------
   compute ID group grain-stress [cleavage sigma_t c phi]
   columns 1-6: xx yy zz xy xz yz, 7-9: s1 >= s2 >= s3 (tension positive);
   with cleavage, 10: normal traction on the cleavage plane (tension +),
   11: shear traction, 12: Mohr-Coulomb utilization with tension cut-off
   max(sigma_n / sigma_t, tau / (c + <-sigma_n> tan phi)), >= 1: fails
------------------------------------------------------------------------- */

ComputeGrainStress::ComputeGrainStress(LAMMPS *_lmp, int narg, char **arg) :
    Compute(_lmp, narg, arg), nmax(0), S(nullptr), out(nullptr), bond(nullptr), avec(nullptr),
    fictitious(nullptr), cleavage(0), ct(0.0), cc(0.0), ctanphi(0.0)
{
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "cleavage") == 0) {
      if (iarg + 4 > narg)
        utils::missing_cmd_args(FLERR, "compute grain-stress cleavage (sigma_t c phi)", error);
      ct = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      cc = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      const double phi = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (!(ct > 0.0) || !(cc > 0.0) || !(phi >= 0.0 && phi < 90.0))
        error->all(FLERR, "Compute grain-stress cleavage: sigma_t = {} and c = {} must be "
                   "positive and 0 <= phi = {} < 90 degrees", ct, cc, phi);
      ctanphi = tan(phi * MathConst::MY_PI / 180.0);
      cleavage = 1;
      iarg += 4;
    } else
      error->all(FLERR, "Unknown compute grain-stress keyword {} (known: cleavage)", arg[iarg]);
  }
  ncol = cleavage ? NCOL_CLEAVAGE : NCOL;
  peratom_flag = 1;
  size_peratom_cols = ncol;
  comm_reverse = 6;
}

ComputeGrainStress::~ComputeGrainStress()
{
  memory->destroy(S);
  memory->destroy(out);
}

void ComputeGrainStress::init()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Compute grain-stress requires atom_style grain");
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Compute grain-stress requires bond_style rbsn/aniso");
  auto fixes = modify->get_fix_by_style("^fictitious-stress$");
  fictitious = fixes.empty() ? nullptr : dynamic_cast<FixFictitiousStress *>(fixes[0]);
}

void ComputeGrainStress::compute_peratom()
{
  if (!bond || !bond->history())
    error->all(FLERR, "Compute grain-stress {} used before a run initialized it and the bond "
               "records exist (run 0 first)", id);
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(S);
    memory->destroy(out);
    memory->create(S, nmax, 6, "grain-stress:S");
    memory->create(out, nmax, ncol, "grain-stress:out");
    array_atom = out;
  }
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < 6; k++) S[i][k] = 0.0;
  bond->grain_stress_tally(S);
  if (fictitious) fictitious->grain_stress_tally(S);
  if (force->newton_bond) comm->reverse_comm(this);

  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) {
      for (int k = 0; k < ncol; k++) out[i][k] = 0.0;
      continue;
    }
    const double vinv = 1.0 / avec->volume[i];
    for (int k = 0; k < 6; k++) out[i][k] = S[i][k] * vinv;
    Eigen::Matrix3d s;
    s << out[i][0], out[i][3], out[i][4], out[i][3], out[i][1], out[i][5], out[i][4], out[i][5],
        out[i][2];
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(s, Eigen::EigenvaluesOnly);
    out[i][6] = es.eigenvalues()[2];
    out[i][7] = es.eigenvalues()[1];
    out[i][8] = es.eigenvalues()[0];
    if (cleavage) {
      double a[3];
      avec->axis_lab(i, a);
      const Eigen::Vector3d an(a[0], a[1], a[2]);
      const Eigen::Vector3d t = s * an;
      const double sn = an.dot(t);
      const double tau = (t - sn * an).norm();
      out[i][9] = sn;
      out[i][10] = tau;
      out[i][11] = std::max(sn / ct, tau / (cc + (sn < 0.0 ? -sn * ctanphi : 0.0)));
    }
  }
}

int ComputeGrainStress::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < 6; k++) buf[m++] = S[i][k];
  return m;
}

void ComputeGrainStress::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < 6; k++) S[list[i]][k] += buf[m++];
}

double ComputeGrainStress::memory_usage()
{
  return (double) nmax * (6 + ncol) * sizeof(double);
}
