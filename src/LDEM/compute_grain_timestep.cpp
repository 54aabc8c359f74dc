/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   compute grain/timestep (see compute_grain_timestep.h)
------------------------------------------------------------------------- */

#include "compute_grain_timestep.h"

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

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

ComputeGrainTimestep::ComputeGrainTimestep(LAMMPS *_lmp, int narg, char **arg) :
    Compute(_lmp, narg, arg), nmax(0), kt(nullptr), kr(nullptr), bond(nullptr), avec(nullptr),
    all_contacts(0)
{
  // compute ID group grain/timestep [contacts broken|all]
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "contacts") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "compute grain/timestep contacts", error);
      if (strcmp(arg[iarg + 1], "broken") == 0)
        all_contacts = 0;
      else if (strcmp(arg[iarg + 1], "all") == 0)
        all_contacts = 1;
      else
        error->all(FLERR, "Compute grain/timestep contacts must be 'broken' or 'all', not {}",
                   arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR, "Unknown compute grain/timestep keyword {} (known: contacts)", arg[iarg]);
  }
  scalar_flag = vector_flag = 1;
  size_vector = 2;
  extscalar = extvector = 0;
  comm_reverse = 6;
  vector = vec;
}

ComputeGrainTimestep::~ComputeGrainTimestep()
{
  memory->destroy(kt);
  memory->destroy(kr);
}

void ComputeGrainTimestep::init()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Compute grain/timestep requires atom_style grain");
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Compute grain/timestep requires bond_style rbsn/aniso");
}

/* ---------------------------------------------------------------------- */

void ComputeGrainTimestep::evaluate()
{
  const int nall = atom->nlocal + atom->nghost;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(kt);
    memory->destroy(kr);
    memory->create(kt, nmax, 3, "grain/timestep:kt");
    memory->create(kr, nmax, 3, "grain/timestep:kr");
  }
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < 3; k++) kt[i][k] = kr[i][k] = 0.0;
  // the fictitious stress stiffens the intact lattice up to the largest longitudinal modulus
  double stiff = 1.0;
  for (auto &ifix : modify->get_fix_by_style("^fictitious-stress$"))
    stiff = MAX(stiff, dynamic_cast<FixFictitiousStress *>(ifix)->stiffening());
  bond->stiffness_diagonal(kt, kr, stiff, all_contacts);
  // with newton bond on, a bond adds to a ghost grain whose owner is elsewhere
  if (force->newton_bond) comm->reverse_comm(this);

  double dtt = INFINITY, dtr = INFINITY;
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double kmax = MAX(kt[i][0], MAX(kt[i][1], kt[i][2]));
    const double rmax = MAX(kr[i][0], MAX(kr[i][1], kr[i][2]));
    const double *I = avec->inertia[i];
    const double Imin = MIN(I[0], MIN(I[1], I[2]));
    if (kmax > 0.0) dtt = MIN(dtt, sqrt(2.0 * atom->rmass[i] / kmax));
    if (rmax > 0.0) dtr = MIN(dtr, sqrt(2.0 * Imin / rmax));
  }
  MPI_Allreduce(&dtt, &vec[0], 1, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(&dtr, &vec[1], 1, MPI_DOUBLE, MPI_MIN, world);
}

double ComputeGrainTimestep::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  evaluate();
  scalar = MIN(vec[0], vec[1]);
  return scalar;
}

void ComputeGrainTimestep::compute_vector()
{
  invoked_vector = update->ntimestep;
  evaluate();
}

/* ---------------------------------------------------------------------- */

int ComputeGrainTimestep::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    for (int k = 0; k < 3; k++) buf[m++] = kt[i][k];
    for (int k = 0; k < 3; k++) buf[m++] = kr[i][k];
  }
  return m;
}

void ComputeGrainTimestep::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    for (int k = 0; k < 3; k++) kt[j][k] += buf[m++];
    for (int k = 0; k < 3; k++) kr[j][k] += buf[m++];
  }
}
