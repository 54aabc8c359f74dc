/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Internal fix LDEM_GRAINS (style GRAIN/DATA), created by atom_style grain.
   It reads the Grains, Vertices and Faces sections of a data file,
     read_data FILE fix LDEM_GRAINS NULL Grains &
                    fix LDEM_GRAINS vertices Vertices fix LDEM_GRAINS faces Faces
   and writes them back in write_data.  The data itself lives in the atom
   style (AtomVecGrain), which carries it through migration and restarts.
   After a run of bond_style rbsn/aniso it also writes the bond records
   (reference state, broken state and contact history of every facet bond)
   as a Bond Records section, which read_data hands back with
     fix LDEM_GRAINS records "Bond Records"
   and the bond style takes instead of building fresh records from the
   faces, so that a run re-read from write_data continues where it stopped.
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

#include <map>
#include <utility>
#include <vector>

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

  // bond records read from a Bond Records section, until the bond style takes them.
  // pending(): a data file with records was read (the same on every rank).
  // record(a, b): the record of the bond between grains a and b, or nullptr when
  // this rank did not keep it (it keeps those of the grains it owned at read time)
  int pending() const { return records_pending; }
  const double *record(tagint a, tagint b);
  // every rank's records passed round all ranks (grains moved after read_data):
  // afterwards record() finds every record of the file on every rank that asks
  void share_records();
  void clear_records();

 private:
  bigint nvertices, nfaces;    // header counts (read) or totals (write)
  int maxnv;                   // most vertices of any face (write)
  bigint nrecords;             // header count (read) or bonds with records (write)
  int records_pending;
  struct Record {
    std::vector<double> v;
    int parts = 0;    // bit mask of the lines read
  };
  std::map<std::pair<tagint, tagint>, Record> records;
  void read_records(int, char *, tagint);
  void check_unique_ids();
  int ids_checked = 0;
  static void ring_callback(int, char *, void *);
  class FixBondHistory *stored_history();
  class AtomVecGrain *avec();
  void count_totals();
};

}    // namespace LAMMPS_NS

#endif
#endif
