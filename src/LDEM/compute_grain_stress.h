/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   compute grain-stress: homogenized (Love-Weber) stress of every grain,
     sigma_i = (1/V_i) sym sum_c F_c (x) (x_c - x_i),
   over the forces F_c the grain's bonds (rbsn/aniso) and fix
   fictitious-stress (if defined) apply at the facet points; tension
   positive.  The bonds' forces include the frictional contacts of broken
   facets; contacts of pair styles and walls are not included.  Per-atom
   array: sxx syy szz sxy sxz syz, the principal stresses s1 >= s2 >= s3,
   and with `cleavage` the tractions on the grain's cleavage plane and
   their Mohr-Coulomb utilization.  Evaluated only on the steps that
   something (dump, compute reduce, a variable) asks for it.
   Doc: doc/compute_grain_stress.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(grain-stress,ComputeGrainStress);
// clang-format on
#else

#ifndef LMP_COMPUTE_GRAIN_STRESS_H
#define LMP_COMPUTE_GRAIN_STRESS_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeGrainStress : public Compute {
 public:
  ComputeGrainStress(class LAMMPS *, int, char **);
  ~ComputeGrainStress() override;
  void init() override;
  void compute_peratom() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  int nmax;
  double **S;        // Love-Weber sums, local + ghost
  double **out;      // per-atom output
  class BondRBSNAniso *bond;
  class AtomVecGrain *avec;
  class FixFictitiousStress *fictitious;
  int cleavage, ncol;           // cleavage-plane columns requested; number of columns
  double ct, cc, ctanphi;       // cleavage strengths: sigma_t, c, tan(phi)
};

}    // namespace LAMMPS_NS

#endif
#endif
