/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   fix point/load: a force applied at a point of a grain, not at its centre,
   or spread as a uniform pressure over a circular pad (keyword radius).
   Each quadrature point of the pad (one point without radius) belongs to the
   grain of the group whose polyhedron holds it (the point may lie on its
   surface, e.g. on a specimen's top face); the points are material points of
   those grains (they move and turn with them), and each grain receives its
   share of the force and the torque of that share about its centroid.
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
  ~FixPointLoad() override;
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
  double point[3];      // the point given, the centre of the pad (lab frame, at the first run)
  double force[3];      // the total force (N)
  double radius;        // radius of the pad (0: a point load)
  int npoints;          // quadrature points of the pad (1 for a point load)
  // the loaded grains (chosen at the first setup, kept in restart files): each carries
  // share[g] of the force at its material point arm[g] (body frame), the centroid of
  // its quadrature points
  int nload;
  tagint *tags;
  double *share;
  double **arm;
  double depth;         // least depth of a quadrature point inside its grain (m)
  double now[4];        // the loaded points now, share-weighted (lab frame), and 1 from owners
  int now_flag;
  class AtomVecGrain *avec;
  void choose_grains();
  void allocate(int);
  void gather();
};

}    // namespace LAMMPS_NS

#endif
#endif
