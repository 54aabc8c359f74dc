/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   fix nve/grain: velocity-Verlet for translation and rigid rotation of
   polyhedral grains with their full principal inertia (quaternion and
   angular momentum, Richardson iteration as in fix nve/asphere).  omega is
   kept consistent with the angular momentum every step, so that fix
   damping/cundall, pair granular and the bonds see the current spin.
   Doc: doc/fix_nve_grain.rst
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(nve/grain,FixNVEGrain);
// clang-format on
#else

#ifndef LMP_FIX_NVE_GRAIN_H
#define LMP_FIX_NVE_GRAIN_H

#include "fix_nve.h"

namespace LAMMPS_NS {

class FixNVEGrain : public FixNVE {
 public:
  FixNVEGrain(class LAMMPS *, int, char **);
  void init() override;
  void initial_integrate(int) override;
  void final_integrate() override;

 private:
  double dtq;
  void blow_up(int);
  class AtomVecGrain *avec;
};

}    // namespace LAMMPS_NS

#endif
#endif
