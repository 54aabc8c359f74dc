/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix grain/timestep (see fix_grain_timestep.h)
------------------------------------------------------------------------- */

#include "fix_grain_timestep.h"

#include "atom.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "compute.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "pair.h"
#include "update.h"

#include "ldem_fracture.h"
#include "ldem_rbsn.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using LDEM::BOND_INTACT;
using LDEM::REC_STATE;

enum { V_ESTIMATE, V_CHANGES, V_RUPTURES, NVECTOR };

/* ----------------------------------------------------------------------
   fix ID group grain/timestep N factor [broken F2] [contacts broken|all] [min dtmin]
------------------------------------------------------------------------- */

FixGrainTimestep::FixGrainTimestep(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), factor(0.0), factor_broken(-1.0), dtmin(0.0), id_dt(nullptr),
    cdt(nullptr), bond(nullptr), nbreak_seen(-1), natoms_seen(-1), nestimates(0.0),
    nchanges(0.0)
{
  if (narg < 5) utils::missing_cmd_args(FLERR, "fix grain/timestep (N factor)", error);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery < 1)
    error->all(FLERR, "Fix grain/timestep: N = {} must be a positive number of steps", nevery);
  factor = utils::numeric(FLERR, arg[4], false, lmp);
  if (!(factor > 0.0 && factor <= 1.0))
    error->all(FLERR, "Fix grain/timestep: factor = {} must be in (0, 1] (a fraction of the "
               "stable-step estimate)", factor);
  std::string contacts = "broken";
  int iarg = 5;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "contacts") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix grain/timestep contacts", error);
      contacts = arg[iarg + 1];
      if (contacts != "broken" && contacts != "all")
        error->all(FLERR, "Fix grain/timestep contacts must be 'broken' or 'all', not {}",
                   contacts);
      iarg += 2;
    } else if (strcmp(arg[iarg], "broken") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix grain/timestep broken", error);
      factor_broken = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(factor_broken > 0.0 && factor_broken <= 1.0))
        error->all(FLERR, "Fix grain/timestep: broken factor = {} must be in (0, 1]",
                   factor_broken);
      iarg += 2;
    } else if (strcmp(arg[iarg], "min") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix grain/timestep min", error);
      dtmin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(dtmin >= 0.0))
        error->all(FLERR, "Fix grain/timestep: min = {} must be >= 0 (time units)", dtmin);
      iarg += 2;
    } else
      error->all(FLERR, "Unknown fix grain/timestep keyword {} (known: broken contacts min)",
                 arg[iarg]);
  }

  if (factor_broken < 0.0) factor_broken = factor;
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extscalar = extvector = 0;

  id_dt = utils::strdup(std::string(id) + "_dt");
  modify->add_compute(fmt::format("{} {} grain/timestep contacts {}", id_dt, group->names[igroup],
                                  contacts));
}

FixGrainTimestep::~FixGrainTimestep()
{
  if (id_dt && modify && modify->ncompute && modify->get_compute_by_id(id_dt))
    modify->delete_compute(id_dt);
  delete[] id_dt;
}

int FixGrainTimestep::setmask()
{
  return END_OF_STEP;
}

void FixGrainTimestep::init()
{
  cdt = modify->get_compute_by_id(id_dt);
  if (!cdt) error->all(FLERR, "Fix grain/timestep: its compute {} is missing", id_dt);
  // ruptures are counted by bond_style rbsn/aniso; without fracture there are none
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (!bond) error->all(FLERR, "Fix grain/timestep requires bond_style rbsn/aniso");
  for (const auto &ifix : modify->get_fix_list())
    if (strcmp(ifix->style, "dt/reset") == 0)
      error->all(FLERR, "Fix grain/timestep and fix dt/reset {} both set the time step: use one",
                 ifix->id);
}

/* ----------------------------------------------------------------------
   every run starts from the estimate of its initial state
------------------------------------------------------------------------- */

void FixGrainTimestep::setup(int /*vflag*/)
{
  bigint natoms_now;
  const bigint nbreak = events(natoms_now);
  estimate(nbreak, natoms_now);
}

/* ----------------------------------------------------------------------
   ruptures on all ranks (one allreduce, only where bonds can break) and
   the present number of grains
------------------------------------------------------------------------- */

bigint FixGrainTimestep::events(bigint &natoms_now)
{
  natoms_now = atom->natoms;
  bigint all = 0;
  if (bond->fracture_on)
    MPI_Allreduce(&bond->nbreak_local, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return all;
}

void FixGrainTimestep::end_of_step()
{
  if (update->ntimestep % nevery) return;
  bigint natoms_now;
  const bigint nbreak = events(natoms_now);
  if (nbreak != nbreak_seen || natoms_now != natoms_seen) estimate(nbreak, natoms_now);
}

/* ----------------------------------------------------------------------
   is any bond of the model broken now (the records, all ranks)?  Asked
   only while no rupture has been counted since the style was created:
   after a restart the broken bonds are in the records, not in the count
------------------------------------------------------------------------- */

bool FixGrainTimestep::any_broken()
{
  int mine = 0;
  if (bond->fracture_on && bond->history() && bond->history()->bondstore) {
    double **bondstore = bond->history()->bondstore;
    int **bondlist = neighbor->bondlist;
    for (int n = 0; n < neighbor->nbondlist && !mine; n++)
      if (bondlist[n][2] > 0 && bondstore[n][REC_STATE] != BOND_INTACT) mine = 1;
  }
  int all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MAX, world);
  return all != 0;
}

/* ----------------------------------------------------------------------
   set the step to factor x the estimate of the present state; nbreak,
   natoms: the ruptures (all ranks) and grains now, from events()
------------------------------------------------------------------------- */

void FixGrainTimestep::estimate(bigint nbreak, bigint natoms_now)
{
  nbreak_seen = nbreak;
  natoms_seen = natoms_now;
  const double est = cdt->compute_scalar();
  nestimates += 1.0;
  if (!std::isfinite(est) || !(est > 0.0))
    error->all(FLERR, "Fix grain/timestep: no stable-step estimate ({}): the group has no bonded "
               "grain", est);
  // broken bonds never heal: once a rupture was counted, some bond is broken
  const bool broken = factor_broken != factor && (nbreak > 0 || any_broken());
  const double dt = (broken ? factor_broken : factor) * est;
  if (dt < dtmin)
    error->all(FLERR, "Fix grain/timestep: the time step would fall to {:.6g}, below min = {:.6g} "
               "(step {})", dt, dtmin, update->ntimestep);
  if (dt == update->dt) return;
  set_timestep(lmp, dt);
  nchanges += 1.0;
}

void FixGrainTimestep::set_timestep(LAMMPS *lmp, double dt)
{
  lmp->update->update_time();
  lmp->update->dt = dt;
  lmp->update->dt_default = 0;
  if (lmp->force->pair) lmp->force->pair->reset_dt();
  for (auto &ifix : lmp->modify->get_fix_list()) ifix->reset_dt();
  lmp->output->reset_dt();
}

/* ---------------------------------------------------------------------- */

double FixGrainTimestep::compute_scalar()
{
  return update->dt;
}

double FixGrainTimestep::compute_vector(int n)
{
  if (n == V_ESTIMATE) return nestimates;
  if (n == V_CHANGES) return nchanges;
  return (double) nbreak_seen;
}
