/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   fix cleavage-split: the replaceable-grain scheme.  Every N steps the
   homogenized (Love-Weber) stress of each grain (compute grain-stress: bond
   springs, fictitious forces, facet contacts) is resolved on the plane
   through the grain's centroid with its cleavage normal (body frame), and a
   grain that meets Mohr-Coulomb with a tension cut-off on that plane is
   replaced by the two grains the plane cuts it into.  The split happens in
   the next step's pre_exchange, where LAMMPS is about to migrate atoms and
   rebuild ghosts and neighbour lists: the new grain, its bonds and special
   lists then go through LAMMPS' own exchange, borders and bond-list build.
   Every rank learns of each split (a short descriptor per split event), so
   bonds stored by neighbours on other ranks follow.
   Doc: doc/fix_cleavage_split.rst, design: doc/cleavage_split.md
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(cleavage-split,FixCleavageSplit);
// clang-format on
#else

#ifndef LMP_FIX_CLEAVAGE_SPLIT_H
#define LMP_FIX_CLEAVAGE_SPLIT_H

#include "fix.h"
#include "ldem_split.h"

#include <vector>

namespace LAMMPS_NS {

class FixCleavageSplit : public Fix {
 public:
  FixCleavageSplit(class LAMMPS *, int, char **);
  ~FixCleavageSplit() override;
  int setmask() override;
  void post_constructor() override;
  void init() override;
  void setup(int) override;
  void post_run() override;
  void pre_exchange() override;
  void end_of_step() override;
  double compute_vector(int) override;

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

  enum { NCOUNT = 10 };

 private:
  // criterion on the cleavage plane
  double sigma_t, cohesion, tanphi;
  // the contact of the new cleavage facet: bond type and normal stiffness
  int btype;
  double kc_cap;
  // limits
  double min_volume, max_aspect;
  int max_generation;
  double dt_factor;    // > 0: lower the time step after splits to this x the estimate

  double **peratom;    // per grain: generation, refused flag
  // counts (global vector): tension, shear, refused by size/shape, refused by
  // generation, deferred (a bonded neighbour failed too), candidates at the last
  // check, grains at the last check, time-step changes, wall time in checks and in
  // splits (s, this rank)
  double count[NCOUNT];

  struct Pending {
    tagint tag;
    int mode;
    double stress[6];
  };
  std::vector<Pending> pending;
  bigint npending_all;
  int dt_check;
  int maxshape_init;

  char *id_stress, *id_dt;
  class ComputeGrainStress *cstress;
  class Compute *cdt;
  class AtomVecGrain *avec;
  class BondRBSNAniso *bond;
  class FixStoreLocal *fix_store_local;
  char *id_fix_store_local;
  int store_local_freq;

  void check();
  LDEM::SplitGeometry geometry(int i) const;
  void check_grains();
  void split_all();
  void split_grains();
  void reset_timestep();
  void special_replace(int i, tagint from, tagint to);
  void special_add(int i, tagint t);
  void append_bond(int i, int type, tagint partner, const double *rec);
};

}    // namespace LAMMPS_NS

#endif
#endif
