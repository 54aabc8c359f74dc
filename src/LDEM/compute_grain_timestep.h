/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   compute grain/timestep: estimate of the critical explicit time step of
   bonded grains, translational and rotational, from the diagonal of each
   grain's stiffness (Yade's GlobalStiffnessTimeStepper form):
     dt_t = sqrt(2) min_i sqrt(m_i / max_w K_ww),
     dt_r = sqrt(2) min_i sqrt(I_min,i / max_w Krot_ww).
   Scalar: min(dt_t, dt_r).  Vector: (dt_t, dt_r).  The bond springs enter,
   scaled by max(1, M_max / E_R) when fix fictitious-stress is defined
   (M_max: its largest longitudinal modulus); contacts do not yet.
   Doc: doc/compute_grain_timestep.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(grain/timestep,ComputeGrainTimestep);
// clang-format on
#else

#ifndef LMP_COMPUTE_GRAIN_TIMESTEP_H
#define LMP_COMPUTE_GRAIN_TIMESTEP_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeGrainTimestep : public Compute {
 public:
  ComputeGrainTimestep(class LAMMPS *, int, char **);
  ~ComputeGrainTimestep() override;
  void init() override;
  double compute_scalar() override;
  void compute_vector() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;

 private:
  int nmax;
  double **kt, **kr;
  double vec[2];
  class BondRBSNAniso *bond;
  class AtomVecGrain *avec;
  int all_contacts;    // 1: every breakable facet counted as a contact (upper bound)
  void evaluate();
};

}    // namespace LAMMPS_NS

#endif
#endif
