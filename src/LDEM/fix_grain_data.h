/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Internal fix LDEM_GRAINS (style GRAIN/DATA), created by atom_style grain.
   It reads the Grains, Vertices and Faces sections of a data file,
     read_data FILE fix LDEM_GRAINS NULL Grains &
                    fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
   and writes them back in write_data.  The data itself lives in the atom
   style (AtomVecGrain), which carries it through migration and restarts.
   Format: doc/data_format.md.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(GRAIN/DATA,FixGrainData);
// clang-format on
#else

#ifndef LMP_FIX_GRAIN_DATA_H
#define LMP_FIX_GRAIN_DATA_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGrainData : public Fix {
 public:
  FixGrainData(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;

  void read_data_header(char *) override;
  void read_data_section(char *, int, char *, tagint) override;
  bigint read_data_skip_lines(char *) override;

  void write_data_header(FILE *, int) override;
  void write_data_section_size(int, int &, int &) override;
  void write_data_section_pack(int, double **) override;
  void write_data_section_keyword(int, FILE *) override;
  void write_data_section(int, FILE *, int, double **, int) override;

 private:
  bigint nvertices, nfaces;    // header counts (read) or totals (write)
  int maxnv;                   // most vertices of any face (write)
  class AtomVecGrain *avec();
  void count_totals();
};

}    // namespace LAMMPS_NS

#endif
#endif
