/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   atom_style grain: one rigid convex polyhedral grain per atom, with bonds.
   Per grain: contact radius, mass, volume, principal moments of inertia,
   orientation quaternion (body = principal frame -> lab), angular momentum,
   omega, torque, the unit normal of the isotropy/cleavage plane (stored in
   the body frame, so that it turns with the grain), and the polyhedron
   (vertices in the body frame, faces with the neighbour grain ID and the
   nucleus distance h).  The polyhedra travel with the atoms between MPI
   ranks and are written to and read from restart files; the data-file
   sections are handled by the fix LDEM_GRAINS (fix_grain_data.h) that this
   style creates.
------------------------------------------------------------------------- */

#ifdef ATOM_CLASS
// clang-format off
AtomStyle(grain,AtomVecGrain);
// clang-format on
#else

#ifndef LMP_ATOM_VEC_GRAIN_H
#define LMP_ATOM_VEC_GRAIN_H

#include "atom_vec.h"
#include "ldem_polyhedron.h"

#include <cstdint>
#include <utility>
#include <vector>

namespace LAMMPS_NS {

class AtomVecGrain : virtual public AtomVec {
 public:
  // polyhedron of one grain: body-frame vertices about the centroid,
  // faces tagged with the neighbour grain ID (<= 0: specimen surface),
  // and h, the nucleus distance across each face
  struct Shape {
    LDEM::ConvexPolyhedron poly;
    std::vector<double> h;
  };

  AtomVecGrain(class LAMMPS *);
  ~AtomVecGrain() override;
  void process_args(int, char **) override;
  void init() override;

  void grow(int) override;
  void grow_pointers() override;
  void copy_bonus(int, int, int) override;
  void clear_bonus() override;
  int pack_exchange_bonus(int, double *) override;
  int unpack_exchange_bonus(int, double *) override;
  int size_restart_bonus() override;
  int pack_restart_bonus(int, double *) override;
  int unpack_restart(double *) override;
  int unpack_restart_bonus(int, double *) override;
  void create_atom_post(int) override;
  void pack_restart_pre(int) override;
  void pack_restart_post(int) override;
  void unpack_restart_init(int) override;
  void data_atom_post(int) override;
  void data_vel(int, const std::vector<std::string> &) override;
  int property_atom(const std::string &) override;
  void pack_property_atom(int, double *, int, int) override;
  double memory_usage_bonus() override;

  // per-grain arrays added by this style (besides LAMMPS' radius, rmass, ...)
  double **inertia;    // principal moments of inertia
  double *volume;      // grain volume
  double **axis;       // unit normal of the isotropy/cleavage plane, body frame

  std::vector<Shape> shape;    // per local atom

  // omega = R diag(1/I) R^T angmom for local atom i
  void omega_from_angmom(int i);
  // lab-frame cleavage normal of local atom i (grain_axis is not sent to ghosts)
  void axis_lab(int i, double a[3]) const;
  // the largest encoded Shape on any rank (sets the exchange buffer size)
  int max_shape_size();
  // empty if the polyhedron of local grain i is complete and consistent, else why not
  std::string check_shape(int i) const;

  static int encoded_size(const Shape &);

  // spatial sort of the local grains along a Hilbert curve (see init()):
  // called by the internal fix LDEM_SORT (the last fix) before the exchange of atoms,
  // where LAMMPS' own sort would come after it; force = at a run's setup
  void sort_local(int force);

 private:
  // sort order: LAMMPS' row-major bins, or the Hilbert curve (default)
  enum { SORT_BINS = 0, SORT_HILBERT = 1 };
  // atom->userbinsize = 2^SORT_SHIFT x the cell size while the Hilbert sort is on: LAMMPS'
  // sort then has one bin and does nothing; any value above SORT_SENTINEL is decoded
  static constexpr int SORT_SHIFT = 600;
  static constexpr double SORT_SENTINEL = 1e150;
  int sort_order;
  int sfc_freq;         // sort every sfc_freq steps (0 = off)
  double sfc_bin;       // cell size of the curve
  bigint sfc_next;      // next step to sort at
  std::vector<std::pair<uint64_t, int>> sfc_keys;
  std::vector<int> sfc_permute, sfc_current;

  int *num_bond;
  int **bond_type;
  int **nspecial;
  double *radius, *rmass;
  double **omega, **angmom, **quat;

  int any_bond_negative;
  int bond_per_atom;
  int *bond_negative;

  void register_field(const char *, void *, int, int);
  static int pack_shape(const Shape &, double *);
  static int unpack_shape(Shape &, const double *);
};

}    // namespace LAMMPS_NS

#endif
#endif
