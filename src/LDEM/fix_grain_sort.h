/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Internal fix LDEM_SORT (style GRAIN/SORT), created by atom_style grain
   when it sorts the grains along a Hilbert curve (the default; see
   AtomVecGrain::init and doc/atom_style_grain.rst).  LAMMPS' own sort runs
   after the exchange of atoms, when every fix has moved its per-atom data
   into the atom arrays; a fix can only act before the exchange.  LDEM_SORT
   is therefore kept the last fix (atom_style grain re-creates it at the end
   of the fix list at every init when another fix came after it), so that
   its pre_exchange comes after those of all other fixes: fix neigh/history
   of the granular pair styles, for example, moves the contact history from
   its neighbour list (local indices) into per-atom arrays there, which a
   permutation of the atoms before it would scramble.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(GRAIN/SORT,FixGrainSort);
// clang-format on
#else

#ifndef LMP_FIX_GRAIN_SORT_H
#define LMP_FIX_GRAIN_SORT_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGrainSort : public Fix {
 public:
  FixGrainSort(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void min_pre_exchange() override;

 private:
  class AtomVecGrain *avec;
};

}    // namespace LAMMPS_NS

#endif
#endif
