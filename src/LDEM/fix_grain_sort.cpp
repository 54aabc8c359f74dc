/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   internal fix LDEM_SORT: the Hilbert sort of atom_style grain (fix_grain_sort.h)
------------------------------------------------------------------------- */

#include "fix_grain_sort.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "error.h"
#include "update.h"

using namespace LAMMPS_NS;

FixGrainSort::FixGrainSort(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), avec(nullptr)
{
  if (narg != 3) error->all(FLERR, "Illegal fix GRAIN/SORT command (an internal fix)");
}

int FixGrainSort::setmask()
{
  return FixConst::PRE_EXCHANGE | FixConst::MIN_PRE_EXCHANGE;
}

void FixGrainSort::init()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Fix {} requires atom_style grain", id);
}

/* ----------------------------------------------------------------------
   sort at a run's setup, not in write_restart (which calls this hook too:
   a restart file keeps the order of the run), and at the reneighbouring
   steps when a sort is due (sort_local returns at once otherwise)
------------------------------------------------------------------------- */

void FixGrainSort::setup_pre_exchange()
{
  if (update->setupflag) avec->sort_local(1);
}

void FixGrainSort::pre_exchange()
{
  avec->sort_local(0);
}

void FixGrainSort::min_pre_exchange()
{
  avec->sort_local(0);
}
