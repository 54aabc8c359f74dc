/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   compute rbsn/fracture (see compute_rbsn_fracture.h)
------------------------------------------------------------------------- */

#include "compute_rbsn_fracture.h"

#include "atom.h"
#include "bond_rbsn_aniso.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "neighbor.h"
#include "update.h"

#include "ldem_fracture.h"
#include "ldem_record.h"

using namespace LAMMPS_NS;
using namespace LDEM;

ComputeRBSNFracture::ComputeRBSNFracture(LAMMPS *_lmp, int narg, char **arg) :
    Compute(_lmp, narg, arg), bond(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal compute rbsn/fracture command: it takes no arguments");
  vector_flag = 1;
  size_vector = 5;
  extvector = -1;    // the counts intensive, the released energy extensive
  extlist = new int[5]{0, 0, 0, 0, 1};
  vector = new double[5];
}

ComputeRBSNFracture::~ComputeRBSNFracture()
{
  delete[] vector;
  delete[] extlist;
}

void ComputeRBSNFracture::init()
{
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Compute rbsn/fracture requires bond_style rbsn/aniso");
}

void ComputeRBSNFracture::compute_vector()
{
  invoked_vector = update->ntimestep;
  bond->ensure_records();
  const int nbondlist = neighbor->nbondlist;
  int **bondlist = neighbor->bondlist;
  double **bondstore = bond->history()->bondstore;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_bond;
  double count[4] = {0.0, 0.0, 0.0, 0.0};
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    if (!(mask[a] & mask[b] & groupbit)) continue;
    // with newton off a bond across ranks is listed on both: count it where A is owned
    LDEM::record::order_ends(tag, a, b);
    if (!newton && a >= nlocal) continue;
    const double st = bondstore[n][REC_STATE];
    if (st == BOND_BROKEN_TENSION) count[0] += 1.0;
    else if (st == BOND_BROKEN_SHEAR) count[1] += 1.0;
    else count[3] += 1.0;
  }
  count[2] = count[0] + count[1];
  double mine[5] = {count[0], count[1], count[2], count[3], bond->erelease_local}, all[5];
  MPI_Allreduce(mine, all, 5, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < 5; k++) vector[k] = all[k];
}
