/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   bond_style rbsn/aniso (see bond_rbsn_aniso.h, doc/bond_rbsn_aniso.rst)
------------------------------------------------------------------------- */

#include "bond_rbsn_aniso.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_bond_history.h"
#include "fix_fictitious_stress.h"
#include "fix_grain_data.h"
#include "fix_store_local.h"
#include "force.h"
#include "math_const.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include "ldem_fracture.h"
#include "ldem_lsq.h"
#include "ldem_polyhedron.h"
#include "ldem_rbsn.h"
#include "ldem_record.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using MathConst::MY_PI;
using namespace LDEM;

/* ---------------------------------------------------------------------- */

BondRBSNAniso::BondRBSNAniso(LAMMPS *_lmp) :
    Bond(_lmp), E(nullptr), alpha(nullptr), breakable(nullptr), strength(nullptr),
    contact(nullptr), fracture_on(0), nbreak_local(0), erelease_local(0.0), defer_groupbit(0),
    bstate(nullptr),
    fict(nullptr), nfict(0), fix_bond_history(nullptr), id_fix_dummy(nullptr), id_fix_history(nullptr),
    r0_max_estimate(0.0), history_updates(0), nmax_rot(0), rotmat(nullptr), commbuf(nullptr),
    fix_store_local(nullptr), id_fix_store_local(nullptr), store_local_freq(0), nbstate_max(0),
    hot(nullptr), ends(nullptr), maxhot(0), nhot(-1), hot_on(0), hot_ncalls(-1), hot_src(nullptr),
    tal(nullptr), maxtal(0), tal_ok(0),
    fs_acc(nullptr), fs_facet(nullptr), fs_groupbit(0), fs_mode(0), fs_nuc(0), fs_stride(0),
    springs_pending(0)
{
  writedata = 1;
  comm_forward = REC_SIZE + 1;    // used once, when the reference records are stored
  partial_flag = 0;
  // placeholder so that the history fix takes this position in the fix list
  id_fix_dummy = utils::strdup("RBSN_DUMMY_HISTORY");
  modify->add_fix(fmt::format("{} all DUMMY", id_fix_dummy));
  id_fix_history = utils::strdup("RBSN_HISTORY");
}

/* ---------------------------------------------------------------------- */

BondRBSNAniso::~BondRBSNAniso()
{
  if (modify->nfix) {
    if (id_fix_dummy && modify->get_fix_by_id(id_fix_dummy)) modify->delete_fix(id_fix_dummy);
    if (fix_bond_history && modify->get_fix_by_id(id_fix_history))
      modify->delete_fix(id_fix_history);
  }
  if (id_fix_store_local && modify->nfix && modify->get_fix_by_id(id_fix_store_local))
    modify->delete_fix(id_fix_store_local);
  delete[] id_fix_dummy;
  delete[] id_fix_history;
  delete[] id_fix_store_local;
  memory->destroy(rotmat);
  memory->destroy(hot);
  memory->destroy(ends);
  memory->destroy(tal);
  memory->destroy(commbuf);
  memory->destroy(bstate);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(E);
    memory->destroy(alpha);
    memory->destroy(breakable);
    memory->destroy(strength);
    memory->destroy(contact);
  }
}

/* ---------------------------------------------------------------------- */

void BondRBSNAniso::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(E, np1, "bond:E");
  memory->create(alpha, np1, "bond:alpha");
  memory->create(setflag, np1, "bond:setflag");
  memory->create(breakable, np1, "bond:breakable");
  memory->create(strength, np1, "bond:strength");
  memory->create(contact, np1, "bond:contact");
  for (int i = 0; i < np1; i++) {
    setflag[i] = 0;
    breakable[i] = 0;
    strength[i] = {0.0, 0.0, 0.0};
    contact[i] = {0.0, 0.0, 0.0};
  }
}

/* ---------------------------------------------------------------------- */

/* ----------------------------------------------------------------------
   bond_style rbsn/aniso [store/local fixID N]
     store/local: every rupture (step, ID1, ID2, mode, x, y, z of the facet)
     goes to a fix STORE/LOCAL with this ID, for dump local every N steps
------------------------------------------------------------------------- */

void BondRBSNAniso::settings(int narg, char **arg)
{
  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "store/local") == 0) {
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "bond_style rbsn/aniso store/local", error);
      delete[] id_fix_store_local;
      id_fix_store_local = utils::strdup(arg[iarg + 1]);
      store_local_freq = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (store_local_freq <= 0)
        error->all(FLERR, "bond_style rbsn/aniso store/local: N = {} must be positive",
                   store_local_freq);
      iarg += 3;
    } else
      error->all(FLERR, "Unknown bond_style rbsn/aniso keyword {} (known: store/local)", arg[iarg]);
  }
  if (id_fix_store_local) {
    auto ifix = modify->get_fix_by_id(id_fix_store_local);
    if (!ifix)
      ifix = modify->add_fix(
          fmt::format("{} all STORE/LOCAL {} 7", id_fix_store_local, store_local_freq));
    fix_store_local = dynamic_cast<FixStoreLocal *>(ifix);
    if (!fix_store_local)
      error->all(FLERR, "bond_style rbsn/aniso store/local: fix {} exists and is not a "
                 "STORE/LOCAL fix", id_fix_store_local);
  }
}

/* ----------------------------------------------------------------------
   bond_coeff T E_R [alpha A] [sigma_t S] [c C] [phi PHI] [kc K] [kt K] [phi_r PHI]
   strengths (Eq. 1 and 2) make the type breakable; a broken facet is a
   frictional contact with normal stiffness kc, tangential kt (default kc)
   and the residual friction angle phi_r (degrees)
------------------------------------------------------------------------- */

void BondRBSNAniso::coeff(int narg, char **arg)
{
  if (narg < 2) error->all(FLERR, "Incorrect args for bond coefficients: bond_coeff T E_R [alpha A]");
  if (!allocated) allocate();
  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);
  const double E_one = utils::numeric(FLERR, arg[1], false, lmp);
  if (!(E_one > 0.0)) error->all(FLERR, "bond_coeff rbsn/aniso: E_R = {} must be positive", E_one);
  double alpha_one = 1.0;
  double sigma_t = -1.0, cohesion = -1.0, phi = 0.0, kc = -1.0, kt = -1.0, phi_r = -1.0;
  int iarg = 2;
  auto value = [&](const char *name, double lo) {
    if (iarg + 1 >= narg)
      utils::missing_cmd_args(FLERR, std::string("bond_coeff rbsn/aniso ") + name, error);
    const double v = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    if (!(v >= lo) || !std::isfinite(v))
      error->all(FLERR, "bond_coeff rbsn/aniso: {} = {} must be a finite number >= {}", name, v,
                 lo);
    iarg += 2;
    return v;
  };
  while (iarg < narg) {
    if (strcmp(arg[iarg], "alpha") == 0)
      alpha_one = value("alpha", 0.0);
    else if (strcmp(arg[iarg], "sigma_t") == 0)
      sigma_t = value("sigma_t", 0.0);
    else if (strcmp(arg[iarg], "c") == 0)
      cohesion = value("c", 0.0);
    else if (strcmp(arg[iarg], "phi") == 0)
      phi = value("phi", 0.0);
    else if (strcmp(arg[iarg], "kc") == 0)
      kc = value("kc", 0.0);
    else if (strcmp(arg[iarg], "kt") == 0)
      kt = value("kt", 0.0);
    else if (strcmp(arg[iarg], "phi_r") == 0)
      phi_r = value("phi_r", 0.0);
    else
      error->all(FLERR,
                 "Unknown bond_coeff rbsn/aniso keyword {} (known: alpha sigma_t c phi kc kt "
                 "phi_r)", arg[iarg]);
  }
  const bool breaks = sigma_t >= 0.0 || cohesion >= 0.0;
  if (breaks) {
    if (sigma_t < 0.0 || cohesion < 0.0)
      error->all(FLERR, "bond_coeff rbsn/aniso: a breakable bond type needs both sigma_t "
                 "(Eq. 1) and c (Eq. 2)");
    if (!(kc > 0.0) || phi_r < 0.0)
      error->all(FLERR, "bond_coeff rbsn/aniso: a breakable bond type needs the contact of its "
                 "broken facets: kc (normal stiffness, force/length, > 0) and phi_r (residual "
                 "friction angle, degrees)");
    if (phi >= 90.0 || phi_r >= 90.0)
      error->all(FLERR, "bond_coeff rbsn/aniso: friction angles phi = {} and phi_r = {} must be "
                 "below 90 degrees", phi, phi_r);
  } else if (kc >= 0.0 || kt >= 0.0 || phi_r >= 0.0 || phi != 0.0)
    error->all(FLERR, "bond_coeff rbsn/aniso: phi, kc, kt and phi_r only apply to a breakable "
               "bond type (give sigma_t and c)");
  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    E[i] = E_one;
    alpha[i] = alpha_one;
    breakable[i] = breaks ? 1 : 0;
    if (breaks) {
      strength[i] = {sigma_t, cohesion, tan(phi * MY_PI / 180.0)};
      contact[i] = {kc, kt >= 0.0 ? kt : kc, tan(phi_r * MY_PI / 180.0)};
    } else {
      strength[i] = {0.0, 0.0, 0.0};
      contact[i] = {0.0, 0.0, 0.0};
    }
    setflag[i] = 1;
    count++;
  }
  if (count == 0) error->all(FLERR, "Incorrect args for bond coefficients");
}

/* ---------------------------------------------------------------------- */

void BondRBSNAniso::init_style()
{
  if (!dynamic_cast<AtomVecGrain *>(atom->style_match("grain")))
    error->all(FLERR, "Bond style rbsn/aniso requires atom_style grain");
  nhot = -1;    // the bond loop's copy of the records: made again at this run's setup
  fracture_on = 0;
  for (int t = 1; t <= atom->nbondtypes; t++)
    if (breakable[t]) fracture_on = 1;
  // the records change only where bonds break (state and contact history)
  if (!fix_bond_history) {
    history_updates = fracture_on;
    auto newfix = modify->replace_fix(
        id_fix_dummy,
        fmt::format("{} all BOND_HISTORY {} {}", id_fix_history, history_updates, (int) REC_SIZE),
        1);
    fix_bond_history = dynamic_cast<FixBondHistory *>(newfix);
    delete[] id_fix_dummy;
    id_fix_dummy = nullptr;
  } else if (fracture_on && !history_updates)
    error->all(FLERR, "Bond style rbsn/aniso: bond types became breakable after the first run; "
               "give the strengths (bond_coeff sigma_t c ...) before the first run");
  fix_bond_history->setflag = setflag;
  // set again by fix fictitious-stress in its init(), which comes after this
  defer_groupbit = 0;
  fict = nullptr;
  nfict = 0;
  springs_pending = 0;
}

/* ----------------------------------------------------------------------
   longest bond (centre to centre), for the ghost cutoff check of Comm
------------------------------------------------------------------------- */

double BondRBSNAniso::equilibrium_distance(int /*i*/)
{
  if (r0_max_estimate == 0.0) {
    double **x = atom->x;
    for (int i = 0; i < atom->nlocal; i++)
      for (int m = 0; m < atom->num_bond[i]; m++) {
        const int j = atom->map(atom->bond_atom[i][m]);
        if (j < 0) continue;
        double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
        domain->minimum_image(d[0], d[1], d[2]);
        r0_max_estimate = MAX(r0_max_estimate, sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
      }
    double tmp;
    MPI_Allreduce(&r0_max_estimate, &tmp, 1, MPI_DOUBLE, MPI_MAX, world);
    r0_max_estimate = tmp;
  }
  // Comm multiplies by 1.5; bonds between rigid grains barely stretch
  return r0_max_estimate / 1.5 * 1.1;
}

/* ----------------------------------------------------------------------
   rotation matrices of all local and ghost grains, once per step
------------------------------------------------------------------------- */

void BondRBSNAniso::update_rotations(double **pnuc, int col)
{
  const int nall = atom->nlocal + atom->nghost;
  if (nall > nmax_rot) {
    nmax_rot = atom->nmax;
    memory->destroy(rotmat);
    memory->create(rotmat, nmax_rot, NROT, "bond:rotmat");
  }
  double **quat = atom->quat;
  if (!pnuc) {
    for (int i = 0; i < nall; i++) rbsn::quat_to_mat(quat[i], rotmat[i]);
    return;
  }
  // and the lab-frame nuclei x + R p (fix fictitious-stress, force average)
  double **x = atom->x;
  for (int i = 0; i < nall; i++) {
    double *R = rotmat[i], v[3];
    rbsn::quat_to_mat(quat[i], R);
    rbsn::matvec(R, pnuc[i] + col, v);
    for (int k = 0; k < 3; k++) R[9 + k] = x[i][k] + v[k];
  }
}

/* ----------------------------------------------------------------------
   reference record of every bond.  Each grain first computes the records of
   its own bond slots from its own face towards the partner; then the record
   made by the grain with the smaller ID (A) is copied over the one made by B,
   so that both copies of a bond (newton bond off, or a bond across ranks) are
   bitwise identical: the two faces of a shared facet agree only to the
   pre-processor's clipping tolerance, which would otherwise show up in the
   forces of small deformations.  One slot per round is forward-communicated.
------------------------------------------------------------------------- */

void BondRBSNAniso::record_from_face(int i, int m, double *rec)
{
  auto avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  double **x = atom->x;
  double **quat = atom->quat;
  tagint *tag = atom->tag;
  const auto &shape = avec->shape[i];
  const tagint jtag = atom->bond_atom[i][m];
  int j = atom->map(jtag);
  if (j < 0)
    error->one(FLERR,
               "Bond style rbsn/aniso: grain {} bonded to grain {}, which is not available "
               "on this rank; increase the ghost cutoff with comm_modify cutoff to at least "
               "the longest bond (centre to centre; estimated {:.4g}); a data file made "
               "with ldem-voronoi --periodic needs boundary p along its periodic directions",
               tag[i], jtag, r0_max_estimate);
  j = domain->closest_image(i, j);
  int f = -1;
  for (int k = 0; k < (int) shape.poly.faces.size(); k++)
    if (shape.poly.faces[k].tag == jtag) {
      f = k;
      break;
    }
  if (f < 0)
    error->one(FLERR,
               "Bond style rbsn/aniso: grains {} and {} are bonded but share no face "
               "(grain {} has no face with neighbour ID {} in the Faces section)",
               tag[i], jtag, tag[i], jtag);

  // the face in the lab frame
  const double *Ri = rotmat[i];
  std::vector<Vec3> loop;
  for (int v : shape.poly.faces[f].v) {
    double p[3];
    rbsn::matvec(Ri, shape.poly.verts[v].data(), p);
    loop.emplace_back(x[i][0] + p[0], x[i][1] + p[1], x[i][2] + p[2]);
  }
  const FacetProperties fp = polygon_properties(loop);
  // this grain's Voronoi nucleus (body frame -> lab)
  const Vec3 nb = nucleus_from_faces(shape.poly, shape.h);
  double nuc[3];
  rbsn::matvec(Ri, nb.data(), nuc);
  // the partner's own nucleus (its offset from its centre, from store_records' comm) lies
  // h from this one; a box length away, the data file is periodic and the boundary not
  double dn = 0.0;
  for (int k = 0; k < 3; k++) {
    const double d = x[j][k] + commbuf[j][k] - x[i][k] - nuc[k];
    dn += d * d;
  }
  if (sqrt(dn) > 2.0 * shape.h[f])
    error->one(FLERR,
               "Bond style rbsn/aniso: the nuclei of bonded grains {} and {} are {:.4g} apart, "
               "but their shared face says {:.4g}: the two grains are a box length apart. A "
               "data file made with ldem-voronoi --periodic needs boundary p along its "
               "periodic directions (see the file's header)",
               tag[i], jtag, sqrt(dn), shape.h[f]);
  for (int k = 0; k < 3; k++) nuc[k] += x[i][k];

  // canonical orientation: A = smaller ID, n from A to B
  const bool iA = record::end_of(tag[i], tag[j]) == record::END_A;
  const int a = iA ? i : j, b = iA ? j : i;
  double n[3], s[3], c[3];
  for (int k = 0; k < 3; k++) {
    n[k] = iA ? fp.normal[k] : -fp.normal[k];
    s[k] = fp.s[k];
    c[k] = fp.centroid[k];
  }
  // flipping n flips t = n x s, hence the sign of Jst
  const double Jst = iA ? fp.Jst : -fp.Jst;
  // nucleus of A: this grain's, or across the facet from it
  double nucA[3];
  for (int k = 0; k < 3; k++) nucA[k] = iA ? nuc[k] : nuc[k] - shape.h[f] * n[k];
  rbsn_make_record(fp.area, c, n, s, fp.Jss, fp.Jtt, Jst, shape.h[f], x[a], x[b], rotmat[a],
                   rotmat[b], quat[a], quat[b], rec, nucA);
}

void BondRBSNAniso::store_records()
{
  update_rotations();
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  double rec[REC_SIZE];

  // a facet carries one bond: a pair listed twice in the Bonds section (in either order)
  // would double its stiffness silently.  With newton bond on, a pair listed in both
  // orders sits on two atoms; it is seen here when both are on this rank.
  const int newton = force->newton_bond;
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      const tagint t = atom->bond_atom[i][m];
      bool twice = false;
      for (int q = m + 1; q < atom->num_bond[i] && !twice; q++) twice = atom->bond_atom[i][q] == t;
      const int j = atom->map(t);
      if (!twice && newton && j >= 0 && j < nlocal && tag[i] < t)
        for (int q = 0; q < atom->num_bond[j] && !twice; q++) twice = atom->bond_atom[j][q] == tag[i];
      if (twice)
        error->one(FLERR, "Bond style rbsn/aniso: the bond between grains {} and {} is listed twice "
                   "(a duplicated line in the Bonds section of the data file?)", tag[i], t);
    }

  // records from a data file's Bond Records section (a run written by write_data),
  // else fresh ones from the faces (the reference state is the present one)
  auto data = dynamic_cast<FixGrainData *>(modify->get_fix_by_id("LDEM_GRAINS"));
  const bool from_file = data && data->pending();
  if (from_file) {
    int missing = 0;
    for (int i = 0; i < nlocal && !missing; i++)
      for (int m = 0; m < atom->num_bond[i]; m++)
        if (atom->bond_type[i][m] > 0 && !data->record(tag[i], atom->bond_atom[i][m])) missing = 1;
    int any;
    MPI_Allreduce(&missing, &any, 1, MPI_INT, MPI_MAX, world);
    if (any) data->share_records();
  }
  // each grain's nucleus relative to its centre (lab frame), for record_from_face's check
  const int nall = nlocal + atom->nghost;
  memory->destroy(commbuf);
  memory->create(commbuf, MAX(atom->nmax, 1), REC_SIZE + 1, "bond:commbuf");
  if (!from_file) {
    auto avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
    for (int i = 0; i < nall; i++)
      for (int k = 0; k <= REC_SIZE; k++) commbuf[i][k] = 0.0;
    for (int i = 0; i < nlocal; i++) {
      const Vec3 nb = nucleus_from_faces(avec->shape[i].poly, avec->shape[i].h);
      rbsn::matvec(rotmat[i], nb.data(), commbuf[i]);
    }
    comm->forward_comm(this);
  }
  for (int i = 0; i < nlocal; i++)
    for (int m = 0; m < atom->num_bond[i]; m++) {
      if (atom->bond_type[i][m] <= 0) continue;
      if (from_file) {
        const double *r = data->record(tag[i], atom->bond_atom[i][m]);
        if (!r)
          error->one(FLERR, "Bond style rbsn/aniso: the data file's Bond Records section has no "
                     "record of the bond between grains {} and {}", tag[i], atom->bond_atom[i][m]);
        for (int k = 0; k < REC_SIZE; k++) rec[k] = r[k];
      } else
        record_from_face(i, m, rec);
      for (int k = 0; k < REC_SIZE; k++) fix_bond_history->update_atom_value(i, m, k, rec[k]);
    }
  if (from_file) data->clear_records();

  // A's record replaces B's, one bond slot per round
  for (int m = 0; m < atom->bond_per_atom; m++) {
    for (int i = 0; i < nlocal; i++) {
      commbuf[i][0] = 0.0;
      if (m < atom->num_bond[i] && atom->bond_type[i][m] > 0 && tag[i] < atom->bond_atom[i][m]) {
        commbuf[i][0] = ubuf(atom->bond_atom[i][m]).d;
        for (int k = 0; k < REC_SIZE; k++)
          commbuf[i][1 + k] = fix_bond_history->get_atom_value(i, m, k);
      }
    }
    comm->forward_comm(this);
    for (int j = 0; j < nall; j++) {
      const tagint btag = (tagint) ubuf(commbuf[j][0]).i;
      if (btag <= 0) continue;
      const int b = atom->map(btag);
      if (b < 0 || b >= nlocal) continue;
      for (int mb = 0; mb < atom->num_bond[b]; mb++)
        if (atom->bond_atom[b][mb] == tag[j])
          for (int k = 0; k < REC_SIZE; k++)
            fix_bond_history->update_atom_value(b, mb, k, commbuf[j][1 + k]);
    }
  }
  memory->destroy(commbuf);
  commbuf = nullptr;
  fix_bond_history->post_neighbor();
}

int BondRBSNAniso::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/,
                                     int * /*pbc*/)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    for (int k = 0; k <= REC_SIZE; k++) buf[m++] = commbuf[j][k];
  }
  return m;
}

void BondRBSNAniso::unpack_forward_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k <= REC_SIZE; k++) commbuf[i][k] = buf[m++];
}

void BondRBSNAniso::ensure_records()
{
  if (!fix_bond_history->stored_flag) {
    fix_bond_history->stored_flag = true;
    store_records();
    nhot = -1;    // the bond loop's copy of them
  }
}

/* ---------------------------------------------------------------------- */

void BondRBSNAniso::compute(int eflag, int vflag)
{
  if (springs_pending)
    error->all(FLERR, "Bond style rbsn/aniso: the spring forces of the last force evaluation "
               "were left to fix fictitious-stress, which did not apply them; a command that "
               "evaluates the bond forces without that fix's pre_reverse step (for example "
               "run_style respa) cannot be used with it");
  ensure_records();
  ev_init(eflag, vflag);
  // fix fictitious-stress (dynamics only; the fix does not act in minimization): the
  // grains' nucleus offsets, for its sums in this loop
  const int fs_on = fict && update->whichflag == 1;
  int ncol = 0;
  double **pnuc = fs_on ? fict->nucleus_offsets(&ncol) : nullptr;
  update_rotations(pnuc, ncol);
  fs_nuc = pnuc != nullptr;

  // fix fictitious-stress: its sums in this loop
  fs_acc = fs_facet = nullptr;
  int merged = 0;
  if (fs_on) {
    // force average: its facet forces join the springs in one pass after the fix's
    // stresses (springs_and_traction), which also decides ruptures on the total force
    // (one fix only: with two, the other's own pass reads the spring state of its bonds)
    fs_acc = fict->begin_tally(&fs_facet, &fs_mode, nfict == 1, &merged);
    fs_stride = fict->acc_stride();
    fs_groupbit = fict->groupbit;
  }
  if (merged && fs_mode == 3) {
    // the symmetric form: its first pass alone, the springs with its forces later
    hot_on = 1;
    refresh_hot();
    const int newton = force->newton_bond;
    if (fs_nuc) newton ? tally_sym<1, 1>() : tally_sym<0, 1>();
    else newton ? tally_sym<1, 0>() : tally_sym<0, 0>();
    springs_pending = 1;
    return;
  }
  if (merged) {
    hot_on = 1;    // the pass with the springs reads the copy, the sums the tally rows
    refresh_hot(fs_mode == 4);
    const int newton = force->newton_bond;
    if (fracture_on) {
      if (fs_mode == 4) newton ? tally_only<1, 1, 1>() : tally_only<0, 1, 1>();
      else newton ? tally_only<1, 0, 1>() : tally_only<0, 0, 1>();
    } else {
      if (fs_mode == 4) newton ? tally_only<1, 1, 0>() : tally_only<0, 1, 0>();
      else newton ? tally_only<1, 0, 0>() : tally_only<0, 0, 0>();
    }
    springs_pending = 1;
    return;
  }
  // the spring state of the bonds whose rupture fix fictitious-stress decides in its own
  // pass (the forms other than force average)
  if (fracture_on && defer_groupbit && neighbor->nbondlist > nbstate_max) {
    nbstate_max = neighbor->nbondlist + neighbor->nbondlist / 4 + 16;
    memory->destroy(bstate);
    memory->create(bstate, nbstate_max, NBS, "bond:bstate");
  }
  // the loops that read only the bond loop's part of the records: the springs, with or
  // without fracture, and the force average's sums from the grains' nuclei (eval's FICT 0,
  // and 2 with mode 4); the other forms read the records' nucleus offsets or weights
  hot_on = !fs_acc || fs_mode == 4 || fs_mode == 3;
  if (hot_on) refresh_hot();
  const int newton = force->newton_bond;
  if (fracture_on) {
    if (evflag) newton ? eval_fict<1, 1, 1>() : eval_fict<0, 1, 1>();
    else newton ? eval_fict<1, 0, 1>() : eval_fict<0, 0, 1>();
  } else {
    if (evflag) newton ? eval_fict<1, 1, 0>() : eval_fict<0, 1, 0>();
    else newton ? eval_fict<1, 0, 0>() : eval_fict<0, 0, 0>();
  }
}

template <int NEWTON, int EVFLAG, int FRAC> void BondRBSNAniso::eval_fict()
{
  if (!fs_acc) eval<NEWTON, EVFLAG, FRAC, 0>();
  else if (fs_mode == 3) eval<NEWTON, EVFLAG, FRAC, 3>();
  else if (!fs_facet) eval<NEWTON, EVFLAG, FRAC, 1>();
  else eval<NEWTON, EVFLAG, FRAC, 2>();
}

/* ----------------------------------------------------------------------
   the bond loop's copy of the records' first REC_HOT values, made again
   after every neighbour build (the history fix then gathers bondstore
   anew from the grains) or when bondstore moved or the bond list changed
------------------------------------------------------------------------- */

void BondRBSNAniso::refresh_hot(int with_tally)
{
  double **bondstore = fix_bond_history->bondstore;
  const int nbondlist = neighbor->nbondlist;
  int **bondlist = neighbor->bondlist;
  // (init_style sets nhot = -1 before every run: LAMMPS resets neighbor->ncalls to 0
  // after the neighbour build of each setup, so the count alone would miss that build)
  if (nhot != nbondlist || hot_ncalls != neighbor->ncalls || hot_src != bondstore) {
    tal_ok = 0;
    copy_hot();
  }
  if (!with_tally || tal_ok) return;
  if (nbondlist > maxtal) {
    maxtal = nbondlist + nbondlist / 8 + 16;
    memory->destroy(tal);
    memory->create(tal, maxtal, lsq::NTAL, "bond:tal");
  }
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    lsq::tally_row(bondstore[n], tal[n]);
    // a broken bond: h < 0 (tally_only skips it; break_bond marks a rupture the same way)
    if (bondstore[n][REC_STATE] != BOND_INTACT) tal[n][lsq::TAL_H] = -1.0;
  }
  tal_ok = 1;
}

void BondRBSNAniso::copy_hot()
{
  double **bondstore = fix_bond_history->bondstore;
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist > maxhot) {
    maxhot = nbondlist + nbondlist / 8 + 16;
    memory->destroy(hot);
    memory->create(hot, maxhot, REC_HOT, "bond:hot");
    memory->destroy(ends);
    memory->create(ends, maxhot, 2, "bond:ends");
  }
  int **bondlist = neighbor->bondlist;
  const tagint *tag = atom->tag;
  for (int n = 0; n < nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;    // not read
    const double *r = bondstore[n];
    double *h = hot[n];
    for (int k = 0; k < REC_HOT; k++) h[k] = r[k];
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    ends[n][0] = a;
    ends[n][1] = b;
  }
  nhot = nbondlist;
  hot_ncalls = neighbor->ncalls;
  hot_src = bondstore;
}

template <int NEWTON>
double BondRBSNAniso::rupture_on_spring(int n, int a, int b, int type, int mode,
                                        const BondState &st, double espring, const double *xa,
                                        const double *xb, const double *Ra, const double *Rb,
                                        double *F, double *TA, double *TB)
{
  const double sv[3] = {st.dn, st.ds, st.dt};
  break_bond(n, a, b, mode, sv, st.Fn, st.Fs, st.Ft);
  // from this step on the facet is a contact
  const double ebond = rbsn_contact(fix_bond_history->bondstore[n], contact[type], xa, xb, Ra,
                                    Rb, F, TA, TB);
  erelease_local += (NEWTON ? 1.0 : local_share(a, b)) * (espring - ebond);
  return ebond;
}

/* ----------------------------------------------------------------------
   the hot loop: no allocation, no virtual calls, no feature branches.
   FRAC (any breakable type): broken facets act as frictional contacts;
   intact bonds of breakable types are checked against Eq. 1 and 2 on their
   spring force, or, where fix fictitious-stress adds a facet force, their
   spring state is kept for that fix to decide on the total force.
   FICT (fix fictitious-stress): the least-squares sums of the fix's strain
   estimate from the intact bonds (after this step's ruptures), the broken
   bonds counted per grain, and with FICT 2 the facet point, normal and half
   area that the fix's force average needs, per bond (half area -1 where the
   fix does not act); with FICT 3 the first pass of its symmetric form: the
   same sums in the same order as the fix's own loops.
------------------------------------------------------------------------- */

template <int NEWTON, int EVFLAG, int FRAC, int FICT> void BondRBSNAniso::eval()
{
  double **x = atom->x;
  double **f = atom->f;
  double **torque = atom->torque;
  double **quat = atom->quat;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  double **bondstore = fix_bond_history->bondstore;
  const int *mask = atom->mask;

  double **facc = fs_acc, **ffacet = fs_facet;
  const int fbit = fs_groupbit;
  const bool fnuc = fs_mode == 4;
  if (nbondlist == 0) return;
  // the records' first REC_HOT values (refresh_hot) where this loop reads no more
  // (compute() decides: hot_on); else the records
  const bool use_hot = hot_on;
  double **hotrec = use_hot ? hot : bondstore;
  // the per-grain rows by index arithmetic (LAMMPS' per-atom arrays, the rotations and the
  // fix's accumulators are contiguous): no load of a row pointer before each scattered
  // access (-3 % of the loop)
  const rbsn::Rows<double> X{x[0], 3}, FF{f[0], 3}, TQ{torque[0], 3}, RM{rotmat[0], NROT},
      AC{facc ? facc[0] : nullptr, fs_stride};
  const rbsn::Rows<const double> QU{quat[0], 4};
  constexpr int SIGN = lsq::FACET_SIGN, HN = lsq::FACET_HN;
  constexpr int PREFETCH = 6, PREFETCH_REC = 24;

  double F[3], TA[3], TB[3];
  for (int n = 0; n < nbondlist; n++) {
    // the rows of a bond a few places ahead: its grains are near in memory (Hilbert order)
    // but their rows are not in the first-level caches, and one bond's arithmetic is too
    // long for the processor to reach the next bond's loads by itself
    if (n + PREFETCH < nbondlist) {
      const int *bp = bondlist[n + PREFETCH];
      for (int e = 0; e < 2; e++) {
        const int j = bp[e];
        X.prefetch(j);
        RM.prefetch(j);
        __builtin_prefetch(QU(j));    // 32 bytes, aligned: one line
        FF.prefetch<1>(j);
        TQ.prefetch<1>(j);
        if (FICT) AC.prefetch<1>(j);
        if (FICT) __builtin_prefetch(mask + j);
      }
    }
    // and the part of its record this loop reads, further ahead: the records are a
    // sequential stream, but at 1e5 grains and more they come from memory, and the
    // scattered rows above keep the hardware's stream prefetch from running far enough
    // (the bond loop -5 % at 1e4 grains without and -2 % with the fictitious stress, -4 %
    // at 1e5 with it)
    if (n + PREFETCH_REC < nbondlist) {
      if (use_hot) {
        prefetch_hot(n + PREFETCH_REC);
        if (FICT == 3) {
          // the symmetric form's row: the part its first pass reads
          __builtin_prefetch(ffacet[n + PREFETCH_REC]);
          __builtin_prefetch(ffacet[n + PREFETCH_REC] + 8);
        }
      } else {
        const char *r = (const char *) bondstore[n + PREFETCH_REC];
        for (int l = 0; l < 320; l += 64) __builtin_prefetch(r + l);
      }
    }
    const int type = bondlist[n][2];
    if (type <= 0) {
      if (FICT == 2) ffacet[n][SIGN] = 0.0;
      continue;
    }
    int a, b;
    bool swapped;
    if (use_hot) {
      a = ends[0][2 * n];
      b = ends[0][2 * n + 1];
      swapped = a != bondlist[n][0];
    } else {
      a = bondlist[n][0];
      b = bondlist[n][1];
      swapped = record::order_ends(tag, a, b);
    }
    // force average of fix fictitious-stress: the spring kernel leaves the facet point and
    // normal of an intact bond where that fix reads them (the same values it would compute)
    double *fc = FICT == 2 ? ffacet[n] : nullptr;
    double ebond;
    if (!FRAC) {
      ebond = rbsn_bond(hotrec[n], E[type], alpha[type], X(a), X(b), RM(a), RM(b),
                        QU(a), QU(b), F, TA, TB, nullptr, fc);
    } else {
      const double *rec = hotrec[n];
      if (rec[REC_STATE] != BOND_INTACT) {
        // a contact: its history is in the full record
        ebond = rbsn_contact(bondstore[n], contact[type], X(a), X(b), RM(a), RM(b), F, TA, TB);
      } else {
        BondState st;
        ebond = rbsn_bond(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a),
                          QU(b), F, TA, TB, &st, fc);
        if (breakable[type]) {
          if (mask[a] & mask[b] & defer_groupbit) {
            // what check_deferred needs: the fictitious force changes Fn and the shear
            // force, not the moments, so those enter as their criterion terms, and the
            // spring's shear force in the lab frame spares it the facet frame
            double *bs = bstate[n];
            bs[BS_DN] = st.dn; bs[BS_DN + 1] = st.ds; bs[BS_DN + 2] = st.dt;
            bs[BS_FN] = st.Fn;
            for (int k = 0; k < 3; k++) bs[BS_T + k] = st.Tl[k];
            bs[BS_IA] = rec[REC_IA];
            bs[BS_BEND] = fracture::bend_term(rec[REC_IA15], st.Ms, st.Mt);
            bs[BS_TWIST] = fracture::twist_term(rec[REC_IA15], st.Mn);
            bs[BS_E] = ebond;
          } else {
            const int mode = fracture::check_fast(strength[type], rec[REC_IA], rec[REC_IA15],
                                                  st.Fn, st.Fs, st.Ft, st.Mn, st.Ms, st.Mt);
            if (mode != BOND_INTACT)
              ebond = rupture_on_spring<NEWTON>(n, a, b, type, mode, st, ebond, X(a), X(b),
                                                RM(a), RM(b), F, TA, TB);
          }
        }
      }
    }
    if (NEWTON || a < nlocal) {
      FF(a)[0] += F[0];
      FF(a)[1] += F[1];
      FF(a)[2] += F[2];
      TQ(a)[0] += TA[0];
      TQ(a)[1] += TA[1];
      TQ(a)[2] += TA[2];
    }
    if (NEWTON || b < nlocal) {
      FF(b)[0] -= F[0];
      FF(b)[1] -= F[1];
      FF(b)[2] -= F[2];
      TQ(b)[0] += TB[0];
      TQ(b)[1] += TB[1];
      TQ(b)[2] += TB[2];
    }
    if (EVFLAG)
      ev_tally_xyz(a, b, nlocal, NEWTON, ebond, F[0], F[1], F[2], X(a)[0] - X(b)[0],
                   X(a)[1] - X(b)[1], X(a)[2] - X(b)[2]);
    if (FICT == 3) {
      // the symmetric form's first pass, as FixFictitiousStress::symmetric_pass1 makes it,
      // from the fix's row of the bond and the grains' nuclei
      const double *r = ffacet[n];
      double nra[3], nrb[3];
      const double *NA, *NB;
      lsq::sym::bond_nuclei(fs_nuc ? rotmat[0] + 9 : nullptr, NROT, a, b, bondstore[n], X(a),
                            X(b), RM(a), RM(b), nra, nrb, NA, NB);
      lsq::sym::tally(r, mask[a] & fbit, mask[b] & fbit, NA, NB, RM(a), RM(b),
                      (NEWTON || a < nlocal) ? AC(a) : nullptr,
                      (NEWTON || b < nlocal) ? AC(b) : nullptr);
    } else if (FICT) {
      const double *rec = hotrec[n];
      if (!(mask[a] & mask[b] & fbit)) {
        if (FICT == 2) fc[SIGN] = 0.0;
      } else if (FRAC && rec[REC_STATE] != BOND_INTACT) {
        // broken facets leave the estimate; counted for its conditioning test
        if (NEWTON || a < nlocal) AC(a)[lsq::ACC_BROKEN] += 1.0;
        if (NEWTON || b < nlocal) AC(b)[lsq::ACC_BROKEN] += 1.0;
        if (FICT == 2) fc[SIGN] = 0.0;
      } else {
        double *ta = (NEWTON || a < nlocal) ? AC(a) : nullptr;
        double *tb = (NEWTON || b < nlocal) ? AC(b) : nullptr;
        if (FICT == 2 && fnuc)
          // the grains' lab-frame nuclei from the fix: D without rotating the offsets
          lsq::tally_bond_nuclei(rec, RM(a) + 9, RM(b) + 9, RM(b), fc + HN, ta, tb);
        else    // (the records' own nucleus offsets: not in the copy, so rec is the record)
          lsq::tally_bond(rec, X(a), X(b), RM(a), RM(b), FICT == 2 ? fc + HN : nullptr,
                          ta, tb);
        // (point and normal from rbsn_bond above: the bond is intact, so the spring
        // kernel computed it, and a rupture in this step would have made it a contact)
        if (FICT == 2) {
          // the area vector from the bond list's first grain: the force pass needs no IDs
          const double sg = swapped ? -1.0 : 1.0, ha = sg * 0.5 * rec[REC_AREA];
          for (int k = 0; k < 3; k++) fc[HN + k] *= ha;
          fc[SIGN] = sg;
        }
      }
    }
  }
}

/* ----------------------------------------------------------------------
   force average of fix fictitious-stress, first pass: the least-squares
   sums of the fix's strain estimate from every intact bond of its group,
   and with FRAC the broken bonds counted per grain, nothing else (the
   springs follow in eval_traction, when the fix has the stresses).  NUC: D
   from the grains' lab-frame nuclei (rotations() rows from column 9) and
   the tally rows, else from the records' own nucleus offsets.
------------------------------------------------------------------------- */

template <int NEWTON, int NUC, int FRAC> void BondRBSNAniso::tally_only()
{
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist == 0) return;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int fbit = fs_groupbit;
  double **rec_of = NUC ? tal : fix_bond_history->bondstore;
  const rbsn::Rows<double> X{atom->x[0], 3}, RM{rotmat[0], NROT}, AC{fs_acc[0], fs_stride};
  const int *EN = ends[0];    // (a, b) of bond n at EN[2n] (refresh_hot made them)
  constexpr int PREFETCH = 16, PREFETCH_REC = 32;
  for (int n = 0; n < nbondlist; n++) {
    if (n + PREFETCH < nbondlist) prefetch_sum_rows<NUC>(bondlist[n + PREFETCH], X, RM, AC, mask);
    if (n + PREFETCH_REC < nbondlist) {
      // the values read: one line of the tally rows, or a whole record
      const char *r = (const char *) rec_of[n + PREFETCH_REC];
      if (NUC) __builtin_prefetch(r);
      else
        for (int l = 0; l < 8 * REC_SIZE; l += 64) __builtin_prefetch(r + l);
    }
    if (bondlist[n][2] <= 0) continue;
    const int a = EN[2 * n], b = EN[2 * n + 1];
    if (!(mask[a] & mask[b] & fbit)) continue;
    const double *rec = rec_of[n];
    double *ta = (NEWTON || a < nlocal) ? AC(a) : nullptr;
    double *tb = (NEWTON || b < nlocal) ? AC(b) : nullptr;
    if (FRAC && (NUC ? rec[lsq::TAL_H] < 0.0 : rec[REC_STATE] != BOND_INTACT)) {
      // broken facets leave the estimate; counted for its conditioning test
      if (ta) ta[lsq::ACC_BROKEN] += 1.0;
      if (tb) tb[lsq::ACC_BROKEN] += 1.0;
      continue;
    }
    if (NUC)
      lsq::tally_row_nuclei(rec, RM(a) + 9, RM(b) + 9, RM(a), RM(b), ta, tb);
    else
      lsq::tally_bond(rec, X(a), X(b), RM(a), RM(b), nullptr, ta, tb);
  }
}

/* ----------------------------------------------------------------------
   symmetric form of fix fictitious-stress, first pass alone (the springs
   follow in eval_symmetric): the sums of LDEM::lsq::sym from the fix's rows
   and the grains' nuclei (NUC: the rotations' rows from column 9, else the
   records'), as the fix's own symmetric_pass1 makes them
------------------------------------------------------------------------- */

template <int NEWTON, int NUC> void BondRBSNAniso::tally_sym()
{
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist == 0) return;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int fbit = fs_groupbit;
  double **rows = fs_facet;
  double **bondstore = fix_bond_history->bondstore;
  const rbsn::Rows<double> X{atom->x[0], 3}, RM{rotmat[0], NROT}, AC{fs_acc[0], fs_stride};
  const int *EN = ends[0];    // (a, b) of bond n at EN[2n] (refresh_hot made them)
  constexpr int PREFETCH = 16, PREFETCH_REC = 32;
  for (int n = 0; n < nbondlist; n++) {
    if (n + PREFETCH < nbondlist) prefetch_sum_rows<NUC>(bondlist[n + PREFETCH], X, RM, AC, mask);
    if (n + PREFETCH_REC < nbondlist) {
      __builtin_prefetch(rows[n + PREFETCH_REC]);
      __builtin_prefetch(rows[n + PREFETCH_REC] + 8);
    }
    if (bondlist[n][2] <= 0) continue;
    const int a = EN[2 * n], b = EN[2 * n + 1];
    double nra[3], nrb[3];
    const double *NA, *NB;
    lsq::sym::bond_nuclei(NUC ? rotmat[0] + 9 : nullptr, NROT, a, b, bondstore[n], X(a), X(b),
                          RM(a), RM(b), nra, nrb, NA, NB);
    lsq::sym::tally(rows[n], mask[a] & fbit, mask[b] & fbit, NA, NB, RM(a), RM(b),
                    (NEWTON || a < nlocal) ? AC(a) : nullptr,
                    (NEWTON || b < nlocal) ? AC(b) : nullptr);
  }
}

void BondRBSNAniso::springs_and_symmetric(double **ts, double **tsc, double **sf,
                                          double **rows, double *fvirial, int vflag)
{
  if (!springs_pending) return;
  springs_pending = 0;
  const int newton = force->newton_bond;
  // (the template's arguments: newton, energy/virial of the springs, the fix's virial,
  // fracture, the grains' nuclei)
#define LDEM_SYM(N, E, V, F, U) eval_symmetric<N, E, V, F, U>(ts, tsc, sf, rows, fvirial)
#define LDEM_SYM_NUC(N, E, V, F) (fs_nuc ? LDEM_SYM(N, E, V, F, 1) : LDEM_SYM(N, E, V, F, 0))
#define LDEM_SYM_FRAC(N, E, V) (fracture_on ? LDEM_SYM_NUC(N, E, V, 1) : LDEM_SYM_NUC(N, E, V, 0))
#define LDEM_SYM_V(N, E) (vflag ? LDEM_SYM_FRAC(N, E, 1) : LDEM_SYM_FRAC(N, E, 0))
  if (newton) evflag ? LDEM_SYM_V(1, 1) : LDEM_SYM_V(1, 0);
  else evflag ? LDEM_SYM_V(0, 1) : LDEM_SYM_V(0, 0);
#undef LDEM_SYM_V
#undef LDEM_SYM_FRAC
#undef LDEM_SYM_NUC
#undef LDEM_SYM
}

/* ----------------------------------------------------------------------
   the pass after tally_sym: the springs of every bond and, on the intact
   bonds of the fix's group, its two force pairs (LDEM::lsq::sym) with
   their torques; f and torque updated once per bond end.  Where fracture
   is on, the criteria of a breakable bond of the group act on its total
   facet force (the spring's and the facet's share of the fictitious
   stress); a facet that fails keeps this step's forces, springs and
   fictitious (this step's energy function includes it), and is a contact
   from the next evaluation on.  Spring energy and virial: this style's
   (ev_tally_xyz); the fictitious virial: the fix's.
------------------------------------------------------------------------- */

template <int NEWTON, int EVFLAG, int VFLAG, int FRAC, int NUC>
void BondRBSNAniso::eval_symmetric(double **ts, double **tsc, double **sf, double **rows,
                                   double *fvirial)
{
  using namespace lsq::sym;
  double **bondstore = fix_bond_history->bondstore;
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist == 0) return;
  int **bondlist = neighbor->bondlist;
  const int nlocal = atom->nlocal;
  const rbsn::Rows<double> X{atom->x[0], 3}, FF{atom->f[0], 3}, TQ{atom->torque[0], 3},
      RM{rotmat[0], NROT};
  const rbsn::Rows<const double> QU{atom->quat[0], 4}, TS{ts[0], NTS}, SF{sf[0], 6};
  const int *EN = ends[0];    // (a, b) of bond n at EN[2n] (refresh_hot made them)
  constexpr int PREFETCH = 6, PREFETCH_REC = 24;
  double v[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (int n = 0; n < nbondlist; n++) {
    // as in eval(): the grains' rows a few bonds ahead, the records further
    if (n + PREFETCH < nbondlist) {
      const int *bp = bondlist[n + PREFETCH];
      for (int e = 0; e < 2; e++) {
        const int j = bp[e];
        X.prefetch(j);
        RM.prefetch(j);
        __builtin_prefetch(QU(j));    // 32 bytes, aligned: one line
        TS.prefetch(j);
        if (FRAC) SF.prefetch(j);
        FF.prefetch<1>(j);
        TQ.prefetch<1>(j);
      }
    }
    if (n + PREFETCH_REC < nbondlist) {
      prefetch_hot(n + PREFETCH_REC);
      __builtin_prefetch(rows[n + PREFETCH_REC]);
    }
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const int a = EN[2 * n], b = EN[2 * n + 1];
    const double *rec = hot[n];
    double F[3], TA[3], TB[3], Ff[3] = {0.0, 0.0, 0.0}, tfa[3] = {0.0, 0.0, 0.0},
                               tfb[3] = {0.0, 0.0, 0.0}, ebond;
    if (FRAC && rec[REC_STATE] != BOND_INTACT) {
      // a contact (its history is in the full record); no fictitious force
      ebond = rbsn_contact(bondstore[n], contact[type], X(a), X(b), RM(a), RM(b), F, TA, TB);
    } else {
      const double *Ta = TS(a), *Tb = TS(b);
      const bool in = Ta[TS_MODE] >= 0.0 && Tb[TS_MODE] >= 0.0;
      if (!FRAC || !breakable[type]) {
        ebond = rbsn_bond(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a), QU(b), F,
                          TA, TB);
      } else {
        BondState st;
        double fc[6];
        ebond = rbsn_bond(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a), QU(b), F,
                          TA, TB, &st, fc);
        if (in) {
          // the criteria on the total facet force
          double Fc[3], Fn, T[3];
          facet_share(SF(a), SF(b), rec[REC_AREA], fc + 3, Fc);
          const int mode = fracture::check_total(
              strength[type], rec[REC_IA], st.Fn, st.Tl, fracture::bend_term(rec[REC_IA15], st.Ms, st.Mt),
              fracture::twist_term(rec[REC_IA15], st.Mn), Fc, fc + 3, Fn, T);
          if (mode != BOND_INTACT) {
            const double sv[3] = {st.dn, st.ds, st.dt};
            break_total(n, a, b, mode, sv, Fn, T, fc + 3, ebond);
          }
        } else {
          const int mode = fracture::check_fast(strength[type], rec[REC_IA], rec[REC_IA15],
                                                st.Fn, st.Fs, st.Ft, st.Mn, st.Ms, st.Mt);
          if (mode != BOND_INTACT)
            ebond = rupture_on_spring<NEWTON>(n, a, b, type, mode, st, ebond, X(a), X(b), RM(a),
                                              RM(b), F, TA, TB);
        }
      }
      if (in) {
        double F1[3], F2[3], nra[3], nrb[3];
        force_pair(rows[n], rec, Ta, Tb, tsc ? tsc[0] + 9 * (bigint) a : nullptr,
                   tsc ? tsc[0] + 9 * (bigint) b : nullptr, F1, F2);
        const double *NA, *NB;
        bond_nuclei(NUC ? ts[0] + TS_NUC : nullptr, NTS, a, b, bondstore[n], X(a), X(b), RM(a),
                    RM(b), nra, nrb, NA, NB);
        pair_loads(F1, F2, X(a), X(b), NA, NB, Ff, tfa, tfb);
      }
    }
    for (int k = 0; k < 3; k++) {
      TA[k] += tfa[k];
      TB[k] += tfb[k];
    }
    end_loads<NEWTON, EVFLAG, VFLAG>(a, b, nlocal, X, FF, TQ, F, Ff, TA, TB, ebond, v);
  }
  if (VFLAG)
    for (int k = 0; k < 6; k++) fvirial[k] += v[k];
}

/* ----------------------------------------------------------------------
   the pass after tally_only: springs of every bond and, on the bonds of the
   fix's group, the fictitious facet force (A/2)(sigma_A + sigma_B) n at the
   same point; f and torque updated once per bond end.  The spring energy
   and virial are this style's (ev_tally_xyz, with the flags of this step's
   compute()), the fictitious virial the fix's.
------------------------------------------------------------------------- */

void BondRBSNAniso::springs_and_traction(double **sf, int fbit, double *fvirial, int vflag)
{
  if (!springs_pending) return;
  springs_pending = 0;
  if (fracture_on) traction_dispatch<1>(sf, fbit, fvirial, vflag);
  else traction_dispatch<0>(sf, fbit, fvirial, vflag);
}

template <int FRAC>
void BondRBSNAniso::traction_dispatch(double **sf, int fbit, double *fvirial, int vflag)
{
  const int newton = force->newton_bond;
  if (evflag) {
    if (vflag) newton ? eval_traction<1, 1, 1, FRAC>(sf, fbit, fvirial) : eval_traction<0, 1, 1, FRAC>(sf, fbit, fvirial);
    else newton ? eval_traction<1, 1, 0, FRAC>(sf, fbit, fvirial) : eval_traction<0, 1, 0, FRAC>(sf, fbit, fvirial);
  } else {
    if (vflag) newton ? eval_traction<1, 0, 1, FRAC>(sf, fbit, fvirial) : eval_traction<0, 0, 1, FRAC>(sf, fbit, fvirial);
    else newton ? eval_traction<1, 0, 0, FRAC>(sf, fbit, fvirial) : eval_traction<0, 0, 0, FRAC>(sf, fbit, fvirial);
  }
}

template <int NEWTON, int EVFLAG, int VFLAG, int FRAC>
void BondRBSNAniso::eval_traction(double **sf, int fbit, double *fvirial)
{
  double **bondstore = fix_bond_history->bondstore;
  const int nbondlist = neighbor->nbondlist;
  if (nbondlist == 0) return;
  int **bondlist = neighbor->bondlist;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const rbsn::Rows<double> X{atom->x[0], 3}, FF{atom->f[0], 3}, TQ{atom->torque[0], 3},
      RM{rotmat[0], NROT};
  const rbsn::Rows<const double> QU{atom->quat[0], 4}, SF{sf[0], 6};
  const int *EN = ends[0];    // (a, b) of bond n at EN[2n] (refresh_hot made them)
  constexpr int PREFETCH = 6, PREFETCH_REC = 24;
  double F[3], Ff[3], TA[3], TB[3], v[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (int n = 0; n < nbondlist; n++) {
    // as in eval(): the grains' rows a few bonds ahead, the records further
    if (n + PREFETCH < nbondlist) {
      const int *bp = bondlist[n + PREFETCH];
      for (int e = 0; e < 2; e++) {
        const int j = bp[e];
        X.prefetch(j);
        RM.prefetch(j);
        __builtin_prefetch(QU(j));    // 32 bytes, aligned: one line
        SF.prefetch(j);
        FF.prefetch<1>(j);
        TQ.prefetch<1>(j);
        __builtin_prefetch(mask + j);
      }
    }
    if (n + PREFETCH_REC < nbondlist) {
      prefetch_hot(n + PREFETCH_REC);
    }
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    const int a = EN[2 * n], b = EN[2 * n + 1];
    const double *rec = hot[n];
    const int in = mask[a] & mask[b] & fbit;
    double S[6], ebond;
    const double *Sab = nullptr;
    if (FRAC && rec[REC_STATE] != BOND_INTACT) {
      // a contact (its history is in the full record); no fictitious force
      ebond = rbsn_contact(bondstore[n], contact[type], X(a), X(b), RM(a), RM(b), F, TA, TB);
      Ff[0] = Ff[1] = Ff[2] = 0.0;
    } else {
      if (in) {
        const double *Sa = SF(a), *Sb = SF(b);
        for (int k = 0; k < 6; k++) S[k] = Sa[k] + Sb[k];
        Sab = S;
      }
      if (!FRAC || !breakable[type]) {
        ebond = rbsn_bond_traction(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a),
                                   QU(b), Sab, F, Ff, TA, TB);
      } else {
        // the criteria on the total facet force where the fix acts, on the spring's
        // elsewhere; a bond that fails keeps this step's spring force (without the
        // fictitious one) and is a contact from the next evaluation on
        BondState st;
        double fc[6];
        ebond = rbsn_bond_traction(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a),
                                   QU(b), Sab, F, Ff, TA, TB, &st, fc);
        if (in) {
          double Fn, T[3];
          const int mode = fracture::check_total(
              strength[type], rec[REC_IA], st.Fn, st.Tl, fracture::bend_term(rec[REC_IA15], st.Ms, st.Mt),
              fracture::twist_term(rec[REC_IA15], st.Mn), Ff, fc + 3, Fn, T);
          if (mode != BOND_INTACT) {
            const double sv[3] = {st.dn, st.ds, st.dt};
            break_total(n, a, b, mode, sv, Fn, T, fc + 3, ebond);
            // this step: the spring alone
            ebond = rbsn_bond(rec, E[type], alpha[type], X(a), X(b), RM(a), RM(b), QU(a),
                              QU(b), F, TA, TB);
            Ff[0] = Ff[1] = Ff[2] = 0.0;
          }
        } else {
          const int mode = fracture::check_fast(strength[type], rec[REC_IA], rec[REC_IA15],
                                                st.Fn, st.Fs, st.Ft, st.Mn, st.Ms, st.Mt);
          if (mode != BOND_INTACT)
            ebond = rupture_on_spring<NEWTON>(n, a, b, type, mode, st, ebond, X(a), X(b), RM(a),
                                              RM(b), F, TA, TB);
        }
      }
    }
    end_loads<NEWTON, EVFLAG, VFLAG>(a, b, nlocal, X, FF, TQ, F, Ff, TA, TB, ebond, v);
  }
  if (VFLAG)
    for (int k = 0; k < 6; k++) fvirial[k] += v[k];
}

/* ----------------------------------------------------------------------
   rupture of bond-list entry n: the record becomes a frictional contact,
   its history starts from the facet force at rupture (ldem_fracture.h)
------------------------------------------------------------------------- */

void BondRBSNAniso::break_bond(int n, int a, int b, int mode, const double *st, double Fn,
                               double Fs, double Ft)
{
  const int type = neighbor->bondlist[n][2];
  double *rec = fix_bond_history->bondstore[n];
  rec[REC_STATE] = mode;
  if (n < nhot && hot_src == fix_bond_history->bondstore) {
    hot[n][REC_STATE] = mode;
    if (tal_ok) tal[n][lsq::TAL_H] = -1.0;    // the sums' pass skips it
  }
  nbreak_local++;
  const ContactParams cw = {contact[type].kc * rec[REC_KW], contact[type].kt * rec[REC_KW],
                           contact[type].mu};
  fracture::init_history(cw, st[0], st[1], st[2], Fn, Fs, Ft, &rec[REC_GAP],
                         &rec[REC_SLIP], &rec[REC_SLIP + 1]);

  // keep the per-atom copies current too (single(), output before the next exchange)
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  for (int side = 0; side < 2; side++) {
    const int i = side ? b : a, j = side ? a : b;
    if (i >= nlocal) continue;
    for (int m = 0; m < atom->num_bond[i]; m++)
      if (atom->bond_atom[i][m] == tag[j])
        for (int k : {(int) REC_STATE, (int) REC_GAP, (int) REC_SLIP, (int) REC_SLIP + 1})
          fix_bond_history->update_atom_value(i, m, k, rec[k]);
  }

  // with newton off a bond across ranks breaks on both: report it where A is owned
  if (fix_store_local && (force->newton_bond || a < nlocal)) {
    FacetKinematics fk;
    facet_kinematics(rec, atom->x[a], atom->x[b], rotmat[a], rotmat[b], fk);
    double data[7];
    data[0] = (double) update->ntimestep;
    data[1] = (double) tag[a];
    data[2] = (double) tag[b];
    data[3] = (double) mode;
    for (int k = 0; k < 3; k++) data[4 + k] = atom->x[a][k] + fk.lA[k];
    fix_store_local->add_data(data, a, b);
  }
}

/* ----------------------------------------------------------------------
   check_deferred (inline, bond_rbsn_aniso.h) is called by fix
   fictitious-stress with its facet force on A (lab frame) for the intact
   breakable bonds it acts on; the spring state is from eval().  Its
   out-of-line parts:
------------------------------------------------------------------------- */

void BondRBSNAniso::facet_normal(int n, int a, double *nl) const
{
  rbsn::matvec(rotmat[a], fix_bond_history->bondstore[n] + REC_N, nl);
}

void BondRBSNAniso::break_deferred(int n, int a, int b, int mode, double Fn, const double *T,
                                   const double *nl)
{
  break_total(n, a, b, mode, bstate[n] + BS_DN, Fn, T, nl, bstate[n][BS_E]);
}

/* a rupture on the total facet force (Fn, T: its normal force and shear
   force in the lab frame; nl: A's facet normal; jump: the spring's
   displacement jump, facet frame; espring: the spring energy at this state),
   from eval_traction or, with the spring state the bond loop kept, from
   break_deferred */
void BondRBSNAniso::break_total(int n, int a, int b, int mode, const double *jump, double Fn,
                                const double *T, const double *nl, double espring)
{
  // the shear force in the facet frame, for the contact's history
  const double *rec = fix_bond_history->bondstore[n];
  double sl[3], tl[3];
  rbsn::matvec(rotmat[a], rec + REC_S, sl);
  rbsn::cross(nl, sl, tl);
  break_bond(n, a, b, mode, jump, Fn, rbsn::dot(T, sl), rbsn::dot(T, tl));
  // the spring's energy at this state (tallied this step) minus the new contact's, on a
  // copy of the record (the contact updates its history when evaluated)
  double r[REC_SIZE], F[3], TA[3], TB[3];
  for (int k = 0; k < REC_SIZE; k++) r[k] = rec[k];
  const int type = neighbor->bondlist[n][2];
  const double ec =
      rbsn_contact(r, contact[type], atom->x[a], atom->x[b], rotmat[a], rotmat[b], F, TA, TB);
  erelease_local += (force->newton_bond ? 1.0 : local_share(a, b)) * (espring - ec);
}

double BondRBSNAniso::local_share(int a, int b) const
{
  const int nlocal = atom->nlocal;
  return 0.5 * ((a < nlocal ? 1.0 : 0.0) + (b < nlocal ? 1.0 : 0.0));
}

/* ----------------------------------------------------------------------
   diagonal stiffness per grain (lab frame), for the stable time step:
   K_f = k_s I + (k_n - k_s) n n; rotational: [l]x^T K_f [l]x + K_phi
------------------------------------------------------------------------- */

void BondRBSNAniso::stiffness_diagonal(double **kt, double **kr, double stiff, int all_contacts)
{
  ensure_records();
  update_rotations();
  double **x = atom->x;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  double **bondstore = fix_bond_history->bondstore;

  for (int n = 0; n < nbondlist; n++) {
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    const double *rec = bondstore[n];
    double kn = stiff * E[type] * rec[REC_KA], ks = alpha[type] * kn;
    double krot = stiff;
    if (rec[REC_STATE] != BOND_INTACT) {
      // a broken facet: contact springs, no moments
      kn = contact[type].kc * rec[REC_KW];
      ks = contact[type].kt * rec[REC_KW];
      krot = 0.0;
    } else if (all_contacts && breakable[type]) {
      // it may become a contact: the stiffer of the two
      kn = MAX(kn, contact[type].kc * rec[REC_KW]);
      ks = MAX(ks, contact[type].kt * rec[REC_KW]);
    }
    double nl[3], sl[3], tl[3];
    rbsn::matvec(rotmat[a], rec + REC_N, nl);
    rbsn::matvec(rotmat[a], rec + REC_S, sl);
    rbsn::cross(nl, sl, tl);
    // rotational spring matrix in the facet frame (n, s, t)
    const double Ek = krot * E[type];
    const double kphi[3][3] = {{alpha[type] * Ek * rec[REC_KJ], 0.0, 0.0},
                               {0.0, Ek * rec[REC_KTT], -Ek * rec[REC_KST]},
                               {0.0, -Ek * rec[REC_KST], Ek * rec[REC_KSS]}};
    const double *fr[3] = {nl, sl, tl};
    double Kf[3][3], Kp[3][3];
    for (int p = 0; p < 3; p++)
      for (int q = 0; q < 3; q++) {
        Kf[p][q] = (p == q ? ks : 0.0) + (kn - ks) * nl[p] * nl[q];
        double s = 0.0;
        for (int u = 0; u < 3; u++)
          for (int w = 0; w < 3; w++) s += fr[u][p] * kphi[u][w] * fr[w][q];
        Kp[p][q] = s;
      }
    for (int side = 0; side < 2; side++) {
      const int i = side ? b : a;
      double arm[3];
      rbsn::matvec(rotmat[i], rec + (side ? REC_ARMB : REC_ARMA), arm);
      // [l]x
      const double L[3][3] = {{0, -arm[2], arm[1]}, {arm[2], 0, -arm[0]}, {-arm[1], arm[0], 0}};
      for (int w = 0; w < 3; w++) {
        kt[i][w] += Kf[w][w];
        double s = 0.0;
        for (int p = 0; p < 3; p++)
          for (int q = 0; q < 3; q++) s += L[p][w] * Kf[p][q] * L[q][w];
        kr[i][w] += s + Kp[w][w];
      }
    }
  }
}

/* ---------------------------------------------------------------------- */

void BondRBSNAniso::grain_stress_tally(double **S)
{
  ensure_records();
  update_rotations();
  double **x = atom->x;
  double **quat = atom->quat;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  const int nlocal = atom->nlocal;
  const int newton = force->newton_bond;
  double **bondstore = fix_bond_history->bondstore;
  double F[3], TA[3], TB[3];
  for (int n = 0; n < nbondlist; n++) {
    const int type = bondlist[n][2];
    if (type <= 0) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    record::order_ends(tag, a, b);
    const double *rec = bondstore[n];
    if (rec[REC_STATE] != BOND_INTACT) {
      double tmp[REC_SIZE];    // the contact law updates its history: use a copy
      for (int k = 0; k < REC_SIZE; k++) tmp[k] = rec[k];
      rbsn_contact(tmp, contact[type], x[a], x[b], rotmat[a], rotmat[b], F, TA, TB);
    } else
      rbsn_bond(rec, E[type], alpha[type], x[a], x[b], rotmat[a], rotmat[b], quat[a], quat[b], F,
                TA, TB);
    // the force acts at the midpoint of the two facet points
    FacetKinematics fk;
    facet_kinematics(rec, x[a], x[b], rotmat[a], rotmat[b], fk);
    double pm[3];
    for (int k = 0; k < 3; k++) pm[k] = x[a][k] + fk.lA[k];
    if (newton || a < nlocal) rbsn::love_weber_tally(S[a], 1.0, F, pm, x[a]);
    if (newton || b < nlocal) rbsn::love_weber_tally(S[b], -1.0, F, pm, x[b]);
  }
}

/* ---------------------------------------------------------------------- */

// a restart file's records are in the memory layout of the build that wrote it: the
// bond style's restart data starts with this mark and the layout (LDEM::REC_LAYOUT)
static constexpr int RESTART_MARK = 0x4c44454d;    // "LDEM"

void BondRBSNAniso::write_restart(FILE *fp)
{
  const int nt = atom->nbondtypes;
  const int head[3] = {RESTART_MARK, REC_LAYOUT, REC_SIZE};
  fwrite(head, sizeof(int), 3, fp);
  fwrite(&E[1], sizeof(double), nt, fp);
  fwrite(&alpha[1], sizeof(double), nt, fp);
  fwrite(&breakable[1], sizeof(int), nt, fp);
  fwrite(&strength[1], sizeof(FractureParams), nt, fp);
  fwrite(&contact[1], sizeof(ContactParams), nt, fp);
}

void BondRBSNAniso::read_restart(FILE *fp)
{
  allocate();
  int head[3] = {0, 0, 0};
  if (comm->me == 0) utils::sfread(FLERR, head, sizeof(int), 3, fp, nullptr, error);
  MPI_Bcast(head, 3, MPI_INT, 0, world);
  if (head[0] != RESTART_MARK || head[1] != REC_LAYOUT || head[2] != REC_SIZE)
    error->all(FLERR, "Bond style rbsn/aniso: this restart file was written by an LDEM build "
               "with another layout of the bond records (layout {}, this build {}); write a data "
               "file with write_data from that build and read it with read_data",
               head[0] == RESTART_MARK ? head[1] : 1, REC_LAYOUT);
  if (comm->me == 0) {
    utils::sfread(FLERR, &E[1], sizeof(double), atom->nbondtypes, fp, nullptr, error);
    utils::sfread(FLERR, &alpha[1], sizeof(double), atom->nbondtypes, fp, nullptr, error);
    utils::sfread(FLERR, &breakable[1], sizeof(int), atom->nbondtypes, fp, nullptr, error);
    utils::sfread(FLERR, &strength[1], sizeof(FractureParams), atom->nbondtypes, fp, nullptr,
                  error);
    utils::sfread(FLERR, &contact[1], sizeof(ContactParams), atom->nbondtypes, fp, nullptr,
                  error);
  }
  MPI_Bcast(&E[1], atom->nbondtypes, MPI_DOUBLE, 0, world);
  MPI_Bcast(&alpha[1], atom->nbondtypes, MPI_DOUBLE, 0, world);
  MPI_Bcast(&breakable[1], atom->nbondtypes, MPI_INT, 0, world);
  MPI_Bcast(&strength[1], atom->nbondtypes * 3, MPI_DOUBLE, 0, world);
  MPI_Bcast(&contact[1], atom->nbondtypes * 3, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->nbondtypes; i++) setflag[i] = 1;
}

void BondRBSNAniso::write_data(FILE *fp)
{
  const double deg = 180.0 / MY_PI;
  for (int i = 1; i <= atom->nbondtypes; i++) {
    fmt::print(fp, "{} {:.17g} alpha {:.17g}", i, E[i], alpha[i]);
    if (breakable[i])
      fmt::print(fp, " sigma_t {:.17g} c {:.17g} phi {:.17g} kc {:.17g} kt {:.17g} phi_r {:.17g}",
                 strength[i].sigma_t, strength[i].c, atan(strength[i].tanphi) * deg,
                 contact[i].kc, contact[i].kt, atan(contact[i].mu) * deg);
    fmt::print(fp, "\n");
  }
}

/* ----------------------------------------------------------------------
   for compute bond/local: energy and the normal force / r of bond i-j
------------------------------------------------------------------------- */

double BondRBSNAniso::single(int type, double rsq, int i, int j, double &fforce)
{
  fforce = 0.0;
  if (type <= 0) return 0.0;
  ensure_records();
  int m = -1;
  const tagint jtag = atom->tag[j];
  for (int k = 0; k < atom->num_bond[i]; k++)
    if (atom->bond_atom[i][k] == jtag) m = k;
  int owner = i;
  if (m < 0) {
    owner = j;
    for (int k = 0; k < atom->num_bond[j]; k++)
      if (atom->bond_atom[j][k] == atom->tag[i]) m = k;
  }
  if (m < 0 || owner >= atom->nlocal) return 0.0;
  double rec[REC_SIZE];
  for (int k = 0; k < REC_SIZE; k++) rec[k] = fix_bond_history->get_atom_value(owner, m, k);
  int a = i, b = j;
  record::order_ends(atom->tag, a, b);
  double Ra[9], Rb[9], F[3], TA[3], TB[3];
  rbsn::quat_to_mat(atom->quat[a], Ra);
  rbsn::quat_to_mat(atom->quat[b], Rb);
  const double r = sqrt(rsq);
  if (rec[REC_STATE] != BOND_INTACT) {
    // broken facet: its contact force (on a copy of the history)
    const double e = rbsn_contact(rec, contact[type], atom->x[a], atom->x[b], Ra, Rb, F, TA, TB);
    double nl[3];
    rbsn::matvec(Ra, rec + REC_N, nl);
    if (r > 0.0) fforce = -rbsn::dot(F, nl) / r;
    return e;
  }
  BondState st;
  const double e = rbsn_bond(rec, E[type], alpha[type], atom->x[a], atom->x[b], Ra, Rb,
                             atom->quat[a], atom->quat[b], F, TA, TB, &st);
  // positive fforce = repulsive; the spring's normal force is positive in tension
  if (r > 0.0) fforce = -st.Fn / r;
  return e;
}

/* ---------------------------------------------------------------------- */

void *BondRBSNAniso::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "E") == 0) return (void *) E;
  if (strcmp(str, "alpha") == 0) return (void *) alpha;
  if (strcmp(str, "breakable") == 0) return (void *) breakable;
  return nullptr;
}

double BondRBSNAniso::memory_usage()
{
  double bytes = Bond::memory_usage();
  bytes += (double) nmax_rot * NROT * sizeof(double);
  bytes += (double) maxhot * REC_HOT * sizeof(double);
  bytes += (double) maxhot * 2 * sizeof(int);    // ends
  bytes += (double) maxtal * lsq::NTAL * sizeof(double);
  bytes += (double) nbstate_max * NBS * sizeof(double);
  return bytes;
}
