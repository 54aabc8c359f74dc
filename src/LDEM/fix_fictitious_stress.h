/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   fix fictitious-stress: transversely isotropic elasticity on the RBSN
   lattice of bond_style rbsn/aniso (Rasmussen & Assis fictitious stress).
   Each step: a corotational strain estimate per grain from the
   displacements of its bonded neighbours' Voronoi nuclei (exact for affine
   fields, also at free surfaces), the fictitious stress
   sigma_f = (C - E_R I) : eps with C the TI stiffness about the grain's
   isotropy-plane normal, and the forces.
   "symmetric": the estimator is linear in the nucleus
   displacements with one weight vector per bond end (ldem_estimator.h), and
   the forces are the exact gradient of W = sum_i V_i/2 eps_i : sigma_i, so
   undamped runs conserve energy; grains with broken or split facets use the
   least-squares estimator, again with its exact-gradient forces.
   The non-symmetric forms: the least-squares estimate with the facet
   force from the two grains' stresses averaged ("average", the default:
   the most accurate near concentrated loads), averaged with
   the normal gradient from the facet's own nucleus jump ("compact"), or the
   nucleus-lever form ("lever").
   Applied before LAMMPS' reverse communication, so ghost contributions are
   summed by LAMMPS and fix damping/cundall sees the total force.
   Doc: doc/fix_fictitious_stress.rst
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(fictitious-stress,FixFictitiousStress);
// clang-format on
#else

#ifndef LMP_FIX_FICTITIOUS_STRESS_H
#define LMP_FIX_FICTITIOUS_STRESS_H

#include "fix.h"
#include "ldem_ti.h"

#include <vector>

namespace LAMMPS_NS {

class FixFictitiousStress : public Fix {
 public:
  FixFictitiousStress(class LAMMPS *, int, char **);
  ~FixFictitiousStress() override;
  int setmask() override;
  void init() override;
  void setup_pre_reverse(int, int) override;
  void setup(int) override;
  void pre_reverse(int, int) override;
  double compute_scalar() override;
  double compute_vector(int) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;

  // for bond_style rbsn/aniso, at the start of its force loop: this step's zeroed
  // accumulators (LDEM::lsq layout), into which the loop makes the least-squares sums of
  // the bonds of this fix's group; *facet: per-bond facet data for force average (the
  // loop fills it, LDEM::lsq::NFACET values per bond), for force symmetric the bonds'
  // rows (the loop reads them, LDEM::lsq::sym::NSROW values per bond), else nullptr
  // *mode: 1 least-squares sums, 2 with the facet data, 3 the symmetric form's first pass
  // (LDEM::lsq::sym layout), 4 as 2 from the grains' nuclei.  merge_ok: the style can
  // leave its springs to a pass after this fix's stresses (the only fix of this style);
  // *merged = 1 where this fix takes that (force average, force symmetric): then the loop
  // makes only the sums (force average: no facet data, *facet nullptr), and pre_reverse()
  // has the style apply springs, contacts and the fix's forces together and decide
  // ruptures on the total force (BondRBSNAniso::springs_and_traction,
  // springs_and_symmetric)
  double **begin_tally(double ***facet, int *mode, int merge_ok, int *merged);
  // for bond_style rbsn/aniso, before its rotations: the grains' nucleus offsets (body
  // frame, rows from column *col) where it should make their lab-frame nuclei, or nullptr;
  // begin_tally's mode is then 4
  double **nucleus_offsets(int *col);
  int acc_stride() const { return nacc; }    // values per row of begin_tally's array
  double memory_usage() override;

  // stiffening of the lattice seen by explicit integration: max(1, M_max / E_R)
  double stiffening() const;
  enum { CHECK_NO = 0, CHECK_WARN = 1, CHECK_ERROR = 2 };
  // Love-Weber sums of the fictitious forces (see BondRBSNAniso::grain_stress_tally)
  void grain_stress_tally(double **S);

 private:
  LDEM::TIConstants ti;
  LDEM::TIStiffness C;
  double E_R;
  int fmode;          // FORCE_SYMMETRIC, FORCE_AVERAGE, FORCE_LEVER or FORCE_COMPACT
  double condmax;     // grains with a worse-conditioned estimator get no fictitious stress
  double condbroken;  // the same for grains with broken bonds
  int slivers;        // symmetric form: add the lattice's energy of the grains' slivers
  int check_mode;     // stiffness check at the first run: CHECK_NO, CHECK_WARN, CHECK_ERROR
  int check_iter;     // its Lanczos iterations
  int check_done;
  double check_ratio; // its lowest over highest eigenvalue of M^-1 K (0: not run)
  double check_dtc;   // its critical time step 2 / omega_max (0: not run)
  int nmax;
  double **acc;       // per grain: T (9) sums of the estimator and broken bonds (1)
                      // (LDEM::lsq layout), or the symmetric form's sums (LDEM::lsq::sym)
  double **accm;      // least-squares forms, per grain: M (9) and C (9) sums, made when its
                      // M^-1 is out of date (LDEM::lsq ACCM_*)
  double **minv;      // per local grain (least-squares forms): M^-1 of its estimator (9),
                      // 1 if usable (1), the broken bonds it was made with (1); symmetric
                      // form: the broken bonds its weights were made with (MI_WBROKEN),
                      // the sliver tensor and the nucleus offset (3, also on ghosts);
                      // force average: the nucleus offset (3, also on ghosts) and C (9);
                      // moves with the grain (exchange, sort)
  double *stale;      // per grain: 1 where minv is out of date (this step's pass 2), or
                      // (symmetric form) where the broken bonds changed since the weights
  int wb_init;        // symmetric form: minv's MI_WBROKEN set (first setup)
  std::vector<std::vector<tagint>> blist;    // per grain: IDs of its broken partners
  std::vector<char> solved;      // per local grain: weights re-solved this step
  std::vector<double> wold;      // ... and its energy before
  double ereleased;   // fictitious energy released by ruptures (symmetric form, all ranks)
  bigint nresolved;   // grains whose weights were re-solved after ruptures (all ranks)
  int comm_round;     // stages 7 and 8: which slice of the broken-partner lists
  int cache_ok;       // minv holds every grain's matrix (0 after a setup)
  bigint cache_natoms;    // the number of grains it was made for (a split changes it)
  double **sf;        // per grain: fictitious stress, lab frame, xx yy zz xy xz yz
  double **gl;        // per grain (compact form only): G (9) and axis (3) in the lab frame,
                      // 1 if the grain has an estimate (13 values)
  double **ts;        // per grain (symmetric form): T' (9, row-major: the lab force of a
                      // body-frame weight vector), the estimator used (LDEM::lsq::sym::EST_*),
                      // and for the force pass the position and the lab-frame nucleus
  double **tsc;       // per grain (symmetric form, slivers yes): the T' of the sliver term
                      // (for the body-frame least-squares vectors), read where ts's mode is
                      // EST_SURF
  double **wbuf;      // per grain, while the weights are handed to the bond records
  int comm_stage;     // what a communication carries: 0 the step's data, 1 the weights
                      // (setup), 2 and 4 the symmetric form's pass-1 and pass-2 sums,
                      // 3 its damage flags, 5 the M and C sums, 6 the stale flags, 7 and 8
                      // the broken-partner lists (reverse to the owners, forward to the
                      // ghosts), 9 the nucleus offsets, 10 their candidates (reverse)
  int nacc;           // accumulator values per grain
  int fwd_sigma;      // symmetric form: the forward communication also carries sf
  bigint nskipped;    // this rank's grains without a usable strain estimate (last step)
  bigint nlsq;        // this rank's grains with the least-squares estimate (symmetric form)
  double elocal;      // fictitious strain energy of this rank's grains (last step)
  double **facets;    // per bond, force average: facet point (3), area vector (3), sign
                      // (lsq::NFACET), from the bond loop or the fix's pass 1; symmetric
                      // form: the bonds' rows (lsq::sym::make_row, sym_rows)
  int maxfacets;
  // symmetric form: the rows are made (0 after the weights or nuclei changed), for this
  // bond list (its length, neighbour build and records), for the grains' nuclei (1) or
  // the records' (0), with the facets' states of this count of the bond style's ruptures
  int srow_ok, srow_n, srow_nuc;
  bigint srow_ncalls, srow_nbreak;
  double **srow_src;
  int qm_ok;          // slivers yes: minv holds the M^-1 of the grains with slivers
                      // (sliver_cache; 0 after the weights or nuclei changed)
  double **xnuc;      // symmetric form: lab-frame nuclei, where the bond loop made none
  int fused_ready;    // the bond loop made this step's sums (begin_tally)
  int fused_facets;   // ... and the facet data
  int fused_springs;  // ... and left its springs to this step's pre_reverse
  int nuc_valid;      // force average and symmetric: the grains' nucleus offsets (minv,
                      // from nuc_col()) are made
  int nuc_ok;         // ... and every record's lie within NUC_TOL h of them
  int nuc_step;       // this step's sums are made from the grains' nuclei (the bond style's
                      // rotations hold them from column 9)
  bigint nuc_natoms;  // the number of grains they were made for (a split changes it)
  bigint nuc_ncalls;  // the neighbour build whose ghosts have them
  class AtomVecGrain *avec;
  class BondRBSNAniso *bond;

  void grow();
  void stiffness_check();
  void check_forces(double *out);
  void compute_strain_and_stress();
  void update_lsq_cache();
  void compute_nuclei();
  void refresh_nuclei();
  int nuc_col() const;    // the column of minv with the nucleus offsets
  void reverse_range(int &k0, int &k1) const;
  // the array a reverse communication of this stage carries values of
  double **reverse_array() const { return (comm_stage == 5 || comm_stage == 10) ? accm : acc; }
  void setup_weights(int after_rupture = 0);
  void grow_facets();
  void broken_lists();
  double **sym_rows();
  const double *lab_nuclei(int &stride);
  void symmetric_pass1();
  void resolve_after_ruptures();
  double shared_stress(int i, const double *SG, const double *R, double *e, double *sl) const;
  void set_surface(int i, const double *S);    // 3x3, symmetric
  double sliver_energy(int i, const double *TL, const double *Mi, const double *R,
                       double *Tc) const;
  void sliver_cache();
  // the first pass's sums per grain (with slivers also the least-squares T), and the values
  // per bond row
  int nsym1() const;
  int nsrow() const;
  void compute_symmetric();
  template <int NEWTON, int VFLAG, int FRAC> void apply_symmetric();
  void tally_symmetric(double **S);
  template <int FRAC> void dispatch(int newton, int vflag);
  template <int MODE, int FRAC> void dispatch_mode(int newton, int vflag);
  template <int NEWTON, int MODE, int VFLAG, int FRAC> void apply_forces();
  template <int MODE> void facet_force(int n, int a, int b, double *F, double *pm) const;
  template <int MODE> void tally(double **S);
};

}    // namespace LAMMPS_NS

#endif
#endif
