/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   fix grain/timestep: the time step follows the present stiffness of the
   grain lattice.  It is set to a fraction of the estimate of compute
   grain/timestep at the start of every run and again at the first check
   after a bond broke or a grain split anywhere (the only events that
   stiffen the lattice: a broken facet becomes a contact of stiffness kc,
   a split grain has less mass).  Checks every N steps cost one integer
   allreduce; the estimate itself costs about one bond loop and is
   evaluated only after such events.  A second factor may apply while any
   bond is broken (keyword broken).
   Doc: doc/fix_grain_timestep.rst
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(grain/timestep,FixGrainTimestep);
// clang-format on
#else

#ifndef LMP_FIX_GRAIN_TIMESTEP_H
#define LMP_FIX_GRAIN_TIMESTEP_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGrainTimestep : public Fix {
 public:
  FixGrainTimestep(class LAMMPS *, int, char **);
  ~FixGrainTimestep() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;

  // change the time step during a run the way fix dt/reset does: elapsed time
  // first, then every fix, the pair style and the output are told (reset_dt)
  static void set_timestep(class LAMMPS *lmp, double dt);

 private:
  double factor;           // dt = factor x estimate
  double factor_broken;    // ... while any bond is broken
  double dtmin;            // stop the run rather than go below this step
  char *id_dt;             // the compute grain/timestep this fix creates
  class Compute *cdt;
  class BondRBSNAniso *bond;
  bigint nbreak_seen;    // ruptures (all ranks) at the last estimate
  bigint natoms_seen;    // grains at the last estimate
  double nestimates;     // estimates made
  double nchanges;       // estimates that changed the step

  bigint events(bigint &natoms_now);
  bool any_broken();
  void estimate(bigint nbreak, bigint natoms_now);
};

}    // namespace LAMMPS_NS

#endif
#endif
