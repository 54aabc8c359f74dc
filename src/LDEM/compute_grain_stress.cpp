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
#include "memory.h"
#include "update.h"

#include <Eigen/Eigenvalues>
#include <cmath>

using namespace LAMMPS_NS;

enum { NCOL = 9 };

ComputeGrainStress::ComputeGrainStress(LAMMPS *_lmp, int narg, char **arg) :
    Compute(_lmp, narg, arg), nmax(0), S(nullptr), out(nullptr), bond(nullptr), avec(nullptr),
    fictitious(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal compute grain-stress command: no arguments");
  peratom_flag = 1;
  size_peratom_cols = NCOL;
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
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(S);
    memory->destroy(out);
    memory->create(S, nmax, 6, "grain-stress:S");
    memory->create(out, nmax, NCOL, "grain-stress:out");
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
      for (int k = 0; k < NCOL; k++) out[i][k] = 0.0;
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
  return (double) nmax * (6 + NCOL) * sizeof(double);
}
