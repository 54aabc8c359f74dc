/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix point/load: a force applied at a point of a grain, not at its centre.
   The grain is the one of the group whose polyhedron holds the point (the
   point may lie on its surface, e.g. the centre of a specimen's top face);
   the point is a material point of that grain (it moves and turns with it),
   and the grain receives the force F and the torque (p - x) x F.
   Doc: doc/fix_point_load.rst
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(point/load,FixPointLoad);
// clang-format on
#else

#ifndef LMP_FIX_POINT_LOAD_H
#define LMP_FIX_POINT_LOAD_H

#include "fix.h"

namespace LAMMPS_NS {

class FixPointLoad : public Fix {
 public:
  FixPointLoad(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void min_setup(int) override;
  void post_force(int) override;
  void min_post_force(int) override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 private:
  double point[3];      // the point given (lab frame, at the first run)
  double force[3];      // the force (N)
  tagint grain;         // the grain that carries it (0: not chosen yet)
  double pbody[3];      // the point in that grain's body frame
  double depth;         // how far inside the grain the point lies (negative: outside, m)
  double now[4];        // the point now (lab frame) and 1 from its owner, gathered on demand
  int now_flag;
  class AtomVecGrain *avec;
  void choose_grain();
  void gather();
};

}    // namespace LAMMPS_NS

#endif
#endif
