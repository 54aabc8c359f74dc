/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   bond_style rbsn/aniso: Rigid-Body-Spring-Network facet bonds between
   polyhedral grains (atom_style grain).  Per bond: 3 linear and 3
   rotational springs at the facet centroid with stiffness from the facet
   area, its second moments, E_R and the nucleus distance h.  The kernel is
   in ldem_rbsn.h; the per-bond reference record is kept by LAMMPS'
   FixBondHistory, so it migrates with the grains and survives restarts.
   Doc: doc/bond_rbsn_aniso.rst
------------------------------------------------------------------------- */

#ifdef BOND_CLASS
// clang-format off
BondStyle(rbsn/aniso,BondRBSNAniso);
// clang-format on
#else

#ifndef LMP_BOND_RBSN_ANISO_H
#define LMP_BOND_RBSN_ANISO_H

#include "bond.h"
#include "ldem_fracture.h"
#include "neighbor.h"

namespace LAMMPS_NS {

class BondRBSNAniso : public Bond {
 public:
  BondRBSNAniso(class LAMMPS *);
  ~BondRBSNAniso() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double equilibrium_distance(int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_data(FILE *) override;
  double single(int, double, int, int, double &) override;
  void *extract(const char *, int &) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;

  // per-type parameters
  double *E;        // E_R, the lattice modulus
  double *alpha;    // shear / normal stiffness ratio
  int *breakable;   // 1 if the type has strengths (Eq. 1 and 2)
  LDEM::FractureParams *strength;
  LDEM::ContactParams *contact;    // the frictional contact of a broken facet
  int fracture_on;                 // any breakable type: the FRAC loop runs
  bigint nbreak_local;             // ruptures computed on this rank since the style was created
  // energy the ruptures computed on this rank released: the spring energy at the rupture
  // state minus the new contact's (its share where newton bond is off and the bond crosses
  // ranks), since the style was created
  double erelease_local;

  // fracture of bonds that also carry a fictitious force is decided by that
  // fix on the total facet force: it sets this group bit in its init()
  int defer_groupbit;
  // spring state of the deferred bonds of this step, by bond-list index: the displacement
  // jump (3, facet frame, for the contact's history at rupture), the spring's normal force,
  // its shear force (3, lab frame), 1/A, and the criteria's moment terms
  // (LDEM::fracture::bend_term, twist_term): what the check on the total force needs
  // without the facet frame, and the spring energy (for the energy a rupture releases)
  static constexpr int BS_DN = 0, BS_FN = 3, BS_T = 4, BS_IA = 7, BS_BEND = 8, BS_TWIST = 9,
                       BS_E = 10, NBS = 11;
  double **bstate;
  // rupture check of bond-list entry n (a: smaller ID) on the spring force
  // plus Ffict, the fictitious facet force on a (lab frame); hn: A n / 2 of a's facet
  // (lab frame) where the caller has it, else nullptr; returns the mode of failure, 0
  // if the bond holds.  Inline: fix fictitious-stress calls it for every intact bond.
  inline int check_deferred(int n, int a, int b, const double *Ff, const double *hn = nullptr)
  {
    const int type = neighbor->bondlist[n][2];
    if (!breakable[type]) return LDEM::BOND_INTACT;
    const double *bs = bstate[n];
    // A's facet normal (lab): from the caller's area vector, else from the record
    double nl[3];
    if (hn) {
      const double s = 2.0 * bs[BS_IA];
      for (int k = 0; k < 3; k++) nl[k] = s * hn[k];
    } else
      facet_normal(n, a, nl);
    // total normal force and shear force (lab frame): the spring's plus Ff's
    double Fn, T[3];
    const int mode = LDEM::fracture::check_total(strength[type], bs[BS_IA], bs[BS_FN],
                                                 bs + BS_T, bs[BS_BEND], bs[BS_TWIST], Ff, nl,
                                                 Fn, T);
    if (mode != LDEM::BOND_INTACT) break_deferred(n, a, b, mode, Fn, T, nl);
    return mode;
  }
  // fix fictitious-stress, set in its init(): the force loop also makes that fix's sums
  // (least-squares sums and facet data, or the symmetric form's first pass), so that the
  // fix need not loop over the bonds again for them.  nullptr: no such fix (reset in init_style)
  class FixFictitiousStress *fict;
  int nfict;    // fixes fictitious-stress on this style (each counts itself in its init())
  // force average of fix fictitious-stress: compute() makes only that fix's sums
  // (tally_only) and leaves the springs to this pass, which the fix calls once it has the
  // grains' stresses (sf: 6 per grain, Voigt, lab frame): the spring force and the
  // fictitious facet force of every intact bond at once, one update of f and torque per
  // grain and bond, and the rupture criteria on their sum; the contacts of broken facets.
  // fbit: the fix's group; fvirial: its global virial (vflag: add to it)
  void springs_and_traction(double **sf, int fbit, double *fvirial, int vflag);
  // the same for the symmetric form: compute() made only its first pass (tally_sym); this
  // pass makes the springs and the fix's two force pairs of every intact bond of its
  // group (ts, tsc: the grains' T' rows, LDEM::lsq::sym; rows: the bonds' rows; sf: the
  // grains' stresses, for the rupture criteria on the total facet force)
  void springs_and_symmetric(double **ts, double **tsc, double **sf, double **rows,
                             double *fvirial, int vflag);

  // diagonal translational (kt) and rotational (kr, lab frame) stiffness
  // per atom, for the time-step estimate; arrays of length nall x 3.
  // stiff: factor on intact bonds (fictitious stiffening); broken facets
  // count with their contact stiffness, and with all_contacts every
  // breakable facet counts as the stiffer of bond and contact
  void stiffness_diagonal(double **kt, double **kr, double stiff, int all_contacts);
  // Love-Weber sums: S[i] += sym(F_c (x) (x_c - x_i)) over the bonds of every
  // local and ghost grain (xx yy zz xy xz yz); the caller reverse-communicates
  void grain_stress_tally(double **S);
  // reference records are stored on the first force evaluation
  void ensure_records();
  class FixBondHistory *history() const { return fix_bond_history; }
  // rotation matrices (row-major, body -> lab) of local and ghost grains, this step
  double **rotations() const { return rotmat; }
  static constexpr int NROT = 12;    // values per row of rotations()

 protected:
  class FixBondHistory *fix_bond_history;
  char *id_fix_dummy, *id_fix_history;
  double r0_max_estimate;
  int history_updates;    // the history fix was created with update_flag 1

  int nmax_rot;
  double **rotmat;    // rotation matrices of local + ghost grains, row-major (9), and
                      // with fix fictitious-stress force average the lab-frame nucleus (3)
  double **commbuf;   // one bond record per grain, while the records are stored
  // the bond loop's part of every record (LDEM::REC_HOT values), by bond-list index: a copy
  // of the history fix's bondstore made after each neighbour build (refresh_hot), so that
  // the loop streams 232 bytes per bond instead of the whole record; a rupture updates
  // both (break_bond).  The full records stay where the contacts, the nuclei, the
  // symmetric form and the output read them.
  double **hot;
  // and the two grains of every bond of the copy, ordered as the record is (A: the
  // smaller ID, record::order_ends): the loops would otherwise read both grains' tags,
  // scattered accesses that their prefetches do not cover
  int **ends;
  int maxhot, nhot;
  int hot_on;    // this step's bond loop reads it (compute())
  bigint hot_ncalls;
  double **hot_src;
  // and, for the pass that makes only fix fictitious-stress's sums from the grains'
  // nuclei (tally_only), the 8 values of every record it reads (LDEM::lsq::tally_row):
  // made with the copy above where that pass runs, else not at all
  double **tal;
  int maxtal, tal_ok;
  void refresh_hot(int with_tally = 0);
  // a row of the copy (232 bytes): its first and last byte and the lines between
  void prefetch_hot(int n) const
  {
    const char *r = (const char *) hot[n];
    for (int l = 0; l < 8 * LDEM::REC_HOT; l += 64) __builtin_prefetch(r + l);
    __builtin_prefetch(r + 8 * LDEM::REC_HOT - 1);
  }
  void copy_hot();

  class FixStoreLocal *fix_store_local;
  char *id_fix_store_local;
  int store_local_freq;
  int nbstate_max;

  void allocate();
  // check_deferred's out-of-line parts: A's lab normal from the record; a rupture
  void facet_normal(int n, int a, double *nl) const;
  void break_deferred(int n, int a, int b, int mode, double Fn, const double *T,
                      const double *nl);
  void break_bond(int n, int a, int b, int mode, const double *st, double Fn, double Fs,
                  double Ft);
  // the share of a bond's energy this rank tallies (as ev_tally)
  double local_share(int a, int b) const;
  void store_records();
  void record_from_face(int, int, double *);
  void update_rotations(double **pnuc = nullptr, int col = 0);
  // this step's fused tally (compute() sets them from fict): accumulators, facet data,
  // the fix's group bit
  double **fs_acc, **fs_facet;
  int fs_groupbit;
  int fs_mode;    // FixFictitiousStress::begin_tally's mode (4: 2 with the grains' nuclei)
  int fs_nuc;     // ... the rotations' rows hold the grains' lab-frame nuclei (column 9)
  int fs_stride;  // ... and the length of a row of its accumulators
  template <int NEWTON, int EVFLAG, int FRAC> void eval_fict();
  // FICT: 0 no fictitious stress, 1 its sums, 2 its sums and facet data, 3 the first pass
  // of its symmetric form
  template <int NEWTON, int EVFLAG, int FRAC, int FICT> void eval();
  // a bond that failed on its spring force alone (mode; its state st, energy espring): a
  // contact from this evaluation on (F, TA, TB replaced), the energy difference released;
  // returns the contact's energy.  Out of the loops' way: called only at a rupture
  template <int NEWTON>
  double rupture_on_spring(int n, int a, int b, int type, int mode, const LDEM::BondState &st,
                           double espring, const double *xa, const double *xb, const double *Ra,
                           const double *Rb, double *F, double *TA, double *TB);
  // the fix's sums alone (NUC: from the grains' nuclei, else the records' offsets), and
  // the pass with the springs that follows
  template <int NEWTON, int NUC, int FRAC> void tally_only();
  template <int FRAC> void traction_dispatch(double **sf, int fbit, double *fvirial, int vflag);
  template <int NEWTON, int NUC> void tally_sym();
  // the grains' rows that the passes making only the fix's sums read for a bond (bp: its
  // bond-list entry; NUC: the nuclei from the rotations' rows, so no positions)
  template <int NUC>
  static void prefetch_sum_rows(const int *bp, const LDEM::rbsn::Rows<double> &X,
                                const LDEM::rbsn::Rows<double> &RM,
                                const LDEM::rbsn::Rows<double> &AC, const int *mask)
  {
    for (int e = 0; e < 2; e++) {
      const int j = bp[e];
      RM.prefetch(j);
      if (!NUC) X.prefetch(j);
      AC.prefetch<1>(j);
      __builtin_prefetch(mask + j);
    }
  }
  // a bond's loads in the passes with the fix's forces: F + Ff on A and -(F + Ff) on B
  // with the torques tA, tB; the spring's energy and virial (F: ev_tally_xyz) and the
  // fix's virial v (Ff)
  template <int NEWTON, int EVFLAG, int VFLAG>
  inline void end_loads(int a, int b, int nlocal, const LDEM::rbsn::Rows<double> &X,
                        const LDEM::rbsn::Rows<double> &FF, const LDEM::rbsn::Rows<double> &TQ,
                        const double *F, const double *Ff, const double *tA, const double *tB,
                        double ebond, double *v)
  {
    if (NEWTON || a < nlocal) {
      double *fa = FF(a), *ta = TQ(a);
      for (int k = 0; k < 3; k++) fa[k] += F[k] + Ff[k];
      for (int k = 0; k < 3; k++) ta[k] += tA[k];
    }
    if (NEWTON || b < nlocal) {
      double *fb = FF(b), *tb = TQ(b);
      for (int k = 0; k < 3; k++) fb[k] -= F[k] + Ff[k];
      for (int k = 0; k < 3; k++) tb[k] += tB[k];
    }
    if (EVFLAG || VFLAG) {
      const double *xa = X(a), *xb = X(b);
      const double d[3] = {xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]};
      if (EVFLAG) ev_tally_xyz(a, b, nlocal, NEWTON, ebond, F[0], F[1], F[2], d[0], d[1], d[2]);
      if (VFLAG) {
        const double fr = (NEWTON || (a < nlocal && b < nlocal)) ? 1.0 : 0.5;
        v[0] += fr * d[0] * Ff[0];
        v[1] += fr * d[1] * Ff[1];
        v[2] += fr * d[2] * Ff[2];
        v[3] += fr * d[0] * Ff[1];
        v[4] += fr * d[0] * Ff[2];
        v[5] += fr * d[1] * Ff[2];
      }
    }
  }
  template <int NEWTON, int EVFLAG, int VFLAG, int FRAC, int NUC>
  void eval_symmetric(double **ts, double **tsc, double **sf, double **rows, double *fvirial);
  template <int NEWTON, int EVFLAG, int VFLAG, int FRAC>
  void eval_traction(double **sf, int fbit, double *fvirial);
  void break_total(int n, int a, int b, int mode, const double *jump, double Fn,
                   const double *T, const double *nl, double espring);
  int springs_pending;    // compute() left this evaluation's springs to springs_and_traction
};

}    // namespace LAMMPS_NS

#endif
#endif
