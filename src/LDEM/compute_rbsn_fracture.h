/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   compute rbsn/fracture: global vector of bond-rupture counts of bond_style
   rbsn/aniso, from the bond records (exact, restart-safe):
     1 broken in tension (Eq. 1), 2 broken in shear (Eq. 2), 3 broken in
     all, 4 intact, of the bonds with both grains in the group.
   Doc: doc/compute_rbsn_fracture.rst
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(rbsn/fracture,ComputeRBSNFracture);
// clang-format on
#else

#ifndef LMP_COMPUTE_RBSN_FRACTURE_H
#define LMP_COMPUTE_RBSN_FRACTURE_H

#include "compute.h"

namespace LAMMPS_NS {

class ComputeRBSNFracture : public Compute {
 public:
  ComputeRBSNFracture(class LAMMPS *, int, char **);
  ~ComputeRBSNFracture() override;
  void init() override;
  void compute_vector() override;

 private:
  class BondRBSNAniso *bond;
};

}    // namespace LAMMPS_NS

#endif
#endif
