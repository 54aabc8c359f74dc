/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   dump grain/vtk: the grain polyhedra as they are now (lab frame) as VTK
   polyhedron cells, and the broken facets (cracks, cleavage facets of split
   grains included) as polygons, in VTK XML unstructured-grid files that
   ParaView reads.  Every rank writes its own pieces (no gather); rank 0
   writes the .pvtu index files that list them.  Per-grain fields: ID, type,
   with a compute grain-stress its stress, principal stresses and cleavage
   utilization, with a fix cleavage-split the generation; per crack: the two
   grain IDs and the mode.
   Doc: doc/dump_grain_vtk.rst
------------------------------------------------------------------------- */

#ifdef DUMP_CLASS
// clang-format off
DumpStyle(grain/vtk,DumpGrainVTK);
// clang-format on
#else

#ifndef LMP_DUMP_GRAIN_VTK_H
#define LMP_DUMP_GRAIN_VTK_H

#include "dump.h"

#include <string>

namespace LAMMPS_NS {

class DumpGrainVTK : public Dump {
 public:
  DumpGrainVTK(class LAMMPS *, int, char **);
  ~DumpGrainVTK() override;
  void write() override;

 protected:
  void init_style() override;
  void write_header(bigint) override {}
  void pack(tagint *) override {}
  void write_data(int, double *) override {}
  int modify_param(int, char **) override;

 private:
  std::string prefix, suffix;    // file name around the '*'
  char *id_stress, *id_split;
  class Compute *cstress;
  class Fix *fsplit;
  int cracks;
  class AtomVecGrain *avec;
  class BondRBSNAniso *bond;

  std::string piece_name(bigint step, const char *kind, int proc, bool with_dir) const;
  void write_grains(bigint step);
  void write_cracks(bigint step);
  void write_index(bigint step, const char *kind, bool grains);
};

}    // namespace LAMMPS_NS

#endif
#endif
