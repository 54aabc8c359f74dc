/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   Internal fix GRAIN/DATA: data-file sections of atom_style grain.
------------------------------------------------------------------------- */

#include "fix_grain_data.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "error.h"
#include "fix_bond_history.h"
#include "force.h"
#include "ldem_rbsn.h"
#include "tokenizer.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ----------------------------------------------------------------------
   the data-file sections of this fix are read line by line in place: a
   line is split into its words on the read buffer (no strings, no
   allocation), and each number must be the whole word (as LAMMPS'
   utils::numeric requires, without its regular expression and message
   formatting per call, which made up half of read_data's time)
------------------------------------------------------------------------- */

namespace {
// the words of the line at buf (up to '#' or the end), in place; returns their number
int split_words(char *buf, std::vector<char *> &w)
{
  w.clear();
  char *p = buf;
  while (*p) {
    while (*p == ' ' || *p == '\t' || *p == '\r') p++;
    if (!*p || *p == '#') break;
    w.push_back(p);
    while (*p && *p != ' ' && *p != '\t' && *p != '\r' && *p != '#') p++;
    if (*p == '#') {
      *p = '\0';
      break;
    }
    if (*p) *p++ = '\0';
  }
  return (int) w.size();
}

// where a word is: the grain of its line (grain > 0), else the start of a line
std::string word_place(tagint grain)
{
  return grain > 0 ? fmt::format("grain {}", grain) : std::string("the first words of a line");
}

// a floating-point word of a section line; a word that is not a finite number is an error
// naming the word, the section and the grain of the line
double word_double(Error *error, const char *w, const char *section, tagint grain)
{
  char *end = nullptr;
  const double v = strtod(w, &end);
  if (end == w || *end != '\0' || !std::isfinite(v))
    error->all(FLERR, "Expected floating point number instead of '{}' in the {} section of the "
               "data file ({})", w, section, word_place(grain));
  return v;
}

long long word_int(Error *error, const char *w, const char *section, tagint grain)
{
  char *end = nullptr;
  errno = 0;
  const long long v = strtoll(w, &end, 10);
  if (end == w || *end != '\0' || errno == ERANGE)
    error->all(FLERR, "Expected integer instead of '{}' in the {} section of the data file ({})",
               w, section, word_place(grain));
  return v;
}
}    // namespace

enum { GRAINS = 0, VERTICES = 1, FACES = 2, RECORDS = 3 };

// a bond record takes NPART lines of at most PER_LINE values: read_data passes
// lines of up to 255 characters, and a value takes up to 24 (%.17g)
static constexpr int PER_LINE = 8;
static constexpr int NPART = (LDEM::REC_SIZE + PER_LINE - 1) / PER_LINE;
static int part_size(int part)
{
  return part < NPART - 1 ? PER_LINE : LDEM::REC_SIZE - PER_LINE * (NPART - 1);
}
static std::pair<tagint, tagint> bond_key(tagint a, tagint b)
{
  return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
}

/* ---------------------------------------------------------------------- */

FixGrainData::FixGrainData(LAMMPS *_lmp, int narg, char **arg) :
    Fix(_lmp, narg, arg), nvertices(0), nfaces(0), maxnv(0), nrecords(0), records_pending(0)
{
  if (narg != 3) error->all(FLERR, "Illegal fix GRAIN/DATA command");
  wd_header = 2;
  wd_section = 3;
}

int FixGrainData::setmask()
{
  return 0;
}

AtomVecGrain *FixGrainData::avec()
{
  auto av = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!av) error->all(FLERR, "Fix {} requires atom_style grain", id);
  return av;
}

void FixGrainData::init()
{
  count_totals();
  // the Bond Records section: written once the bond style holds records
  nrecords = 0;
  wd_header = 2;
  wd_section = 3;
  if (stored_history()) {
    bigint mine = 0;
    const int newton = force->newton_bond;
    for (int i = 0; i < atom->nlocal; i++)
      for (int m = 0; m < atom->num_bond[i]; m++)
        if (atom->bond_type[i][m] > 0 && (newton || atom->tag[i] < atom->bond_atom[i][m])) mine++;
    MPI_Allreduce(&mine, &nrecords, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (nrecords > 0) {
      wd_header = 3;
      wd_section = 4;
    }
  }
}

/* ----------------------------------------------------------------------
   the history fix of bond_style rbsn/aniso once it holds the bond records
------------------------------------------------------------------------- */

FixBondHistory *FixGrainData::stored_history()
{
  auto bond = dynamic_cast<BondRBSNAniso *>(force->bond);
  if (!bond || !bond->history() || !bond->history()->stored_flag) return nullptr;
  return bond->history();
}

void FixGrainData::count_totals()
{
  AtomVecGrain *av = avec();
  bigint mine[2] = {0, 0}, all[2];
  int mymax = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    mine[0] += av->shape[i].poly.verts.size();
    mine[1] += av->shape[i].poly.faces.size();
    for (const auto &f : av->shape[i].poly.faces) mymax = MAX(mymax, (int) f.v.size());
  }
  MPI_Allreduce(mine, all, 2, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&mymax, &maxnv, 1, MPI_INT, MPI_MAX, world);
  nvertices = all[0];
  nfaces = all[1];
}

/* ----------------------------------------------------------------------
   header lines "N vertices" and "N faces"
------------------------------------------------------------------------- */

void FixGrainData::read_data_header(char *line)
{
  ValueTokenizer values(line);
  bigint n = 0;
  try {
    n = values.next_bigint();
  } catch (TokenizerException &) {
    error->all(FLERR, "Invalid header line in data file: {}", utils::trim(line));
  }
  if (n <= 0) error->all(FLERR, "Invalid header line in data file: {}", utils::trim(line));
  if (strstr(line, "vertices"))
    nvertices = n;
  else if (strstr(line, "faces"))
    nfaces = n;
  else if (strstr(line, "records"))
    nrecords = n;
  else
    error->all(FLERR, "Fix {} cannot read data file header line: {}", id, utils::trim(line));
}

bigint FixGrainData::read_data_skip_lines(char *keyword)
{
  if (strcmp(keyword, "Grains") == 0) return atom->natoms;
  if (strcmp(keyword, "Vertices") == 0) {
    if (nvertices <= 0)
      error->all(FLERR, "Data file has a Vertices section but no 'N vertices' header line");
    return nvertices;
  }
  if (strcmp(keyword, "Faces") == 0) {
    if (nfaces <= 0)
      error->all(FLERR, "Data file has a Faces section but no 'N faces' header line");
    return nfaces;
  }
  if (strcmp(keyword, "Bond Records") == 0) {
    if (nrecords <= 0)
      error->all(FLERR, "Data file has a Bond Records section but no 'N bond records' header "
                 "line");
    return nrecords * NPART;
  }
  error->all(FLERR, "Fix {} cannot read data file section {}", id, keyword);
  return 0;
}

/* ----------------------------------------------------------------------
   one chunk of lines of the Grains, Vertices or Faces section
------------------------------------------------------------------------- */

void FixGrainData::read_data_section(char *keyword, int n, char *buf, tagint id_offset)
{
  if (strcmp(keyword, "Bond Records") == 0) {
    read_records(n, buf, id_offset);
    return;
  }
  AtomVecGrain *av = avec();
  const int section = strcmp(keyword, "Grains") == 0 ? GRAINS
      : strcmp(keyword, "Vertices") == 0             ? VERTICES
                                                     : FACES;
  if (atom->map_style == Atom::MAP_NONE) error->all(FLERR, "Fix {} requires an atom map", id);
  if (section == GRAINS && !ids_checked) check_unique_ids();

  const int nlocal = atom->nlocal;
  double **x = atom->x;
  double **quat = atom->quat;
  bigint nmine = 0;

  char *next;
  std::vector<char *> words;
  for (int iline = 0; iline < n; iline++) {
    next = strchr(buf, '\n');
    if (!next) error->all(FLERR, "Unexpected end of data file in the {} section", keyword);
    *next = '\0';
    char *line = buf;
    buf = next + 1;
    if (split_words(line, words) == 0) {
      // blank lines do not count: read_data hands over exactly the header count
      error->all(FLERR, "Blank line inside the {} section of the data file", keyword);
    }
    const tagint itag = (tagint) word_int(error, words[0], keyword, 0) + id_offset;
    if (itag <= 0 || itag > atom->map_tag_max)
      error->all(FLERR, "{} section of data file refers to grain {}, which does not exist",
                 keyword, itag);
    const int i = atom->map(itag);
    if (i < 0 || i >= nlocal) continue;
    nmine++;
    auto &shape = av->shape[i];
    auto num = [&](int k) { return word_double(error, words[k], keyword, itag); };
    auto inum = [&](int k) { return word_int(error, words[k], keyword, itag); };

    if (section == GRAINS) {
      if (words.size() != 11)
        error->one(FLERR,
                   "Grains section: the line of grain {} has {} values, expected 11 "
                   "(ID I1 I2 I3 qw qi qj qk ax ay az); truncated line?",
                   itag, words.size());
      double v[10];
      for (int k = 0; k < 10; k++) v[k] = num(k + 1);
      for (int k = 0; k < 3; k++)
        if (!(v[k] > 0.0) || !std::isfinite(v[k]))
          error->one(FLERR, "Grains section: grain {} has a non-positive moment of inertia {}",
                     itag, v[k]);
      double qn = sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
      if (!(fabs(qn - 1.0) < 1e-6))
        error->one(FLERR, "Grains section: the quaternion of grain {} has norm {}, not 1", itag,
                   qn);
      double an = sqrt(v[7] * v[7] + v[8] * v[8] + v[9] * v[9]);
      if (!(fabs(an - 1.0) < 1e-6))
        error->one(FLERR, "Grains section: the cleavage-plane normal of grain {} has length {}, "
                   "not 1", itag, an);
      for (int k = 0; k < 3; k++) av->inertia[i][k] = v[k];
      // a quaternion of unit norm to round-off is taken as written (normalizing it again
      // would move it by an ulp, and write_data + read_data would not give back the state)
      if (fabs(qn - 1.0) < 1e-14) qn = 1.0;
      for (int k = 0; k < 4; k++) quat[i][k] = v[3 + k] / qn;
      // cleavage normal: lab frame in the file, body frame in memory
      const LDEM::Mat3 R = LDEM::quat_to_rotation(quat[i]);
      const LDEM::Vec3 ab = R.transpose() * LDEM::Vec3(v[7] / an, v[8] / an, v[9] / an);
      for (int k = 0; k < 3; k++) av->axis[i][k] = ab[k];
      av->omega_from_angmom(i);

    } else if (section == VERTICES) {
      if (words.size() != 5)
        error->one(FLERR, "Vertices section: a line of grain {} has {} values, expected 5 "
                   "(ID k x y z); truncated line?", itag, words.size());
      if (!(av->inertia[i][0] > 0.0))
        error->one(FLERR, "Vertices section: grain {} has no Grains entry; is the Grains section "
                   "missing from the data file, or placed after Vertices?", itag);
      const long long k = inum(1);
      if (k < 0 || k > 100000)
        error->one(FLERR, "Vertices section: invalid vertex index {} of grain {}", k, itag);
      LDEM::Vec3 p;
      for (int d = 0; d < 3; d++) p[d] = num(2 + d) - x[i][d];
      const LDEM::Mat3 R = LDEM::quat_to_rotation(quat[i]);
      auto &verts = shape.poly.verts;
      if ((int) verts.size() <= k) verts.resize(k + 1, LDEM::Vec3::Constant(NAN));
      if (!std::isnan(verts[k][0]))
        error->one(FLERR, "Vertices section: vertex {} of grain {} is given twice", k, itag);
      verts[k] = R.transpose() * p;

    } else {
      if (words.size() < 8 || words.size() != 5 + (size_t) atoi(words[4]))
        error->one(FLERR, "Faces section: a line of grain {} has {} values, expected "
                   "5 + nv (ID k neighbour-ID h nv v_0 ... v_nv-1, nv >= 3); truncated line?",
                   itag, words.size());
      const long long k = inum(1);
      if (k < 0 || k > 100000)
        error->one(FLERR, "Faces section: invalid face index {} of grain {}", k, itag);
      auto &faces = shape.poly.faces;
      if ((int) faces.size() <= k) {
        faces.resize(k + 1);
        shape.h.resize(k + 1, -1.0);
      }
      if (!faces[k].v.empty())
        error->one(FLERR, "Faces section: face {} of grain {} is given twice", k, itag);
      faces[k].tag = (tagint) inum(2);
      if (faces[k].tag > 0) faces[k].tag += id_offset;
      shape.h[k] = num(3);
      const int nv = (int) inum(4);
      const int nverts = shape.poly.verts.size();
      for (int j = 0; j < nv; j++) {
        const long long idx = inum(5 + j);
        if (idx < 0 || idx >= nverts || std::isnan(shape.poly.verts[idx][0]))
          error->one(FLERR, "Faces section: face {} of grain {} uses vertex {}, which the "
                     "Vertices section does not give", k, itag, idx);
        faces[k].v.push_back(idx);
      }
    }
  }

  // every line must have found its grain on some rank
  bigint nall;
  MPI_Allreduce(&nmine, &nall, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (nall != n)
    error->all(FLERR, "{} section of data file: {} of {} lines refer to grains that do not exist",
               keyword, n - nall, n);
}

/* ----------------------------------------------------------------------
   LAMMPS checks only that the largest atom ID is not below the number of
   atoms, so an ID given twice in the Atoms section (with another one left out)
   would surface later as a Grains line without its grain.  On one rank the
   atom map points at one of the atoms that share an ID; across ranks, when the
   IDs should be 1..N, the sums of the IDs and of their squares (mod 2^64)
   tell (one ID given twice and another missing change the first sum).
------------------------------------------------------------------------- */

void FixGrainData::check_unique_ids()
{
  ids_checked = 1;
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  tagint dup = 0;
  for (int i = 0; i < nlocal && !dup; i++)
    if (atom->map(tag[i]) != i) dup = tag[i];
  tagint dupall;
  MPI_Allreduce(&dup, &dupall, 1, MPI_LMP_TAGINT, MPI_MAX, world);
  if (dupall)
    error->all(FLERR, "Atoms section of data file: grain ID {} is given twice", dupall);
  if (atom->map_tag_max != atom->natoms) return;    // IDs with gaps: nothing more to tell
  uint64_t s[2] = {0, 0}, sall[2];
  for (int i = 0; i < nlocal; i++) {
    const uint64_t t = (uint64_t) tag[i];
    s[0] += t;
    s[1] += t * t;
  }
  MPI_Allreduce(s, sall, 2, MPI_UINT64_T, MPI_SUM, world);
  const unsigned __int128 n = (unsigned __int128) atom->natoms;
  const uint64_t e1 = (uint64_t) (n * (n + 1) / 2);
  const uint64_t e2 = (uint64_t) (n * (n + 1) * (2 * n + 1) / 6);
  if (sall[0] != e1 || sall[1] != e2)
    error->all(FLERR, "Atoms section of data file: the grain IDs are not unique (an ID is "
               "given twice and another one is missing; the largest is {} for {} grains)",
               atom->map_tag_max, atom->natoms);
}

/* ----------------------------------------------------------------------
   one chunk of the Bond Records section: "ID1 ID2 part v_0 ... v_k" with the
   record of the bond ID1-ID2 in NPART lines.  A rank keeps the records of the
   bonds of the grains it owns (the bond style asks for them on its first
   force evaluation; share_records() covers grains that moved in between).
------------------------------------------------------------------------- */

void FixGrainData::read_records(int n, char *buf, tagint id_offset)
{
  if (atom->map_style == Atom::MAP_NONE) error->all(FLERR, "Fix {} requires an atom map", id);
  const int nlocal = atom->nlocal;
  records_pending = 1;
  std::vector<char *> words;
  const char *sec = "Bond Records";
  for (int iline = 0; iline < n; iline++) {
    char *next = strchr(buf, '\n');
    if (!next) error->all(FLERR, "Unexpected end of data file in the Bond Records section");
    *next = '\0';
    char *line = buf;
    buf = next + 1;
    const int nw = split_words(line, words);
    if (nw == 0) error->all(FLERR, "Blank line inside the Bond Records section of the data file");
    if (nw < 4) {
      std::string text;
      for (int k = 0; k < nw; k++) text += (k ? " " : "") + std::string(words[k]);
      error->all(FLERR, "Bond Records section: line '{}' is too short (ID1 ID2 part values...)",
                 text);
    }
    const tagint a = (tagint) word_int(error, words[0], sec, 0) + id_offset;
    const tagint b = (tagint) word_int(error, words[1], sec, 0) + id_offset;
    const long long part = word_int(error, words[2], sec, 0);
    if (a <= 0 || b <= 0 || a == b || a > atom->map_tag_max || b > atom->map_tag_max)
      error->all(FLERR, "Bond Records section: bond {} {} refers to grains that do not exist", a, b);
    if (part < 0 || part >= NPART)
      error->all(FLERR, "Bond Records section: part {} of bond {} {} is not in 0..{} (a file "
                 "written by another version of LDEM?)", part, a, b, NPART - 1);
    if ((int) words.size() != 3 + part_size(part))
      error->all(FLERR, "Bond Records section: part {} of bond {} {} has {} values, expected {}; "
                 "truncated line?", part, a, b, words.size() - 3, part_size(part));
    const int ia = atom->map(a), ib = atom->map(b);
    if (!((ia >= 0 && ia < nlocal) || (ib >= 0 && ib < nlocal))) continue;
    Record &r = records[bond_key(a, b)];
    if (r.v.empty()) r.v.assign(LDEM::REC_SIZE, 0.0);
    if (r.parts & (1 << part))
      error->one(FLERR, "Bond Records section: part {} of bond {} {} is given twice", part, a, b);
    r.parts |= 1 << part;
    for (int k = 0; k < part_size(part); k++) {
      char *end = nullptr;
      const double v = strtod(words[3 + k], &end);
      if (end == words[3 + k] || *end != '\0')
        error->one(FLERR, "Expected floating point number instead of '{}' in the Bond Records "
                   "section of the data file (bond {} {})", words[3 + k], a, b);
      if (!std::isfinite(v))
        error->one(FLERR, "Bond Records section: bond {} {} has a value that is not finite", a, b);
      r.v[LDEM::rec_file_index(PER_LINE * part + k)] = v;    // file column -> layout
    }
  }
}

const double *FixGrainData::record(tagint a, tagint b)
{
  auto it = records.find(bond_key(a, b));
  if (it == records.end()) return nullptr;
  if (it->second.parts != (1 << NPART) - 1)
    error->one(FLERR, "Bond Records section: the record of bond {} {} is incomplete (lines "
               "missing from the data file)", a, b);
  return it->second.v.data();
}

void FixGrainData::clear_records()
{
  records.clear();
  records_pending = 0;
}

/* ----------------------------------------------------------------------
   pass every rank's records round the ring; each rank keeps those of the
   bonds of its own grains.  Only needed when grains changed rank between
   read_data and the first run (displace_atoms, balance, ...).
------------------------------------------------------------------------- */

void FixGrainData::share_records()
{
  const int per = 3 + LDEM::REC_SIZE;
  std::vector<double> buf;
  buf.reserve(records.size() * per);
  for (const auto &kv : records) {
    buf.push_back(ubuf(kv.first.first).d);
    buf.push_back(ubuf(kv.first.second).d);
    buf.push_back(kv.second.parts);
    buf.insert(buf.end(), kv.second.v.begin(), kv.second.v.end());
  }
  comm->ring(buf.size(), sizeof(double), buf.data(), 0, ring_callback, nullptr, (void *) this, 0);
}

void FixGrainData::ring_callback(int n, char *cbuf, void *ptr)
{
  auto self = (FixGrainData *) ptr;
  const double *buf = (const double *) cbuf;
  const int per = 3 + LDEM::REC_SIZE;
  const int nlocal = self->atom->nlocal;
  for (int m = 0; m + per <= n; m += per) {
    const tagint a = (tagint) ubuf(buf[m]).i, b = (tagint) ubuf(buf[m + 1]).i;
    const int ia = self->atom->map(a), ib = self->atom->map(b);
    if (!((ia >= 0 && ia < nlocal) || (ib >= 0 && ib < nlocal))) continue;
    Record &r = self->records[std::make_pair(a, b)];
    if (r.parts == (1 << NPART) - 1) continue;
    r.parts = (int) buf[m + 2];
    r.v.assign(buf + m + 3, buf + m + per);
  }
}

/* ---------------------------------------------------------------------- */

void FixGrainData::write_data_header(FILE *fp, int mth)
{
  // write_data without init (the -restart2data switch) calls this on rank 0 only, before
  // init() counted the totals: on one rank the local counts are the totals
  if (nvertices == 0 && comm->nprocs == 1) {
    AtomVecGrain *av = avec();
    for (int i = 0; i < atom->nlocal; i++) {
      nvertices += av->shape[i].poly.verts.size();
      nfaces += av->shape[i].poly.faces.size();
    }
  }
  if (mth == 0) utils::print(fp, "{} vertices\n", nvertices);
  if (mth == 1) utils::print(fp, "{} faces\n", nfaces);
  if (mth == 2) utils::print(fp, "{} bond records\n", nrecords);
}

void FixGrainData::write_data_section_size(int mth, int &nx, int &ny)
{
  AtomVecGrain *av = avec();
  const int nlocal = atom->nlocal;
  count_totals();
  nx = 0;
  if (mth == GRAINS) {
    nx = nlocal;
    ny = 11;
  } else if (mth == VERTICES) {
    for (int i = 0; i < nlocal; i++) nx += av->shape[i].poly.verts.size();
    ny = 5;
  } else if (mth == FACES) {
    for (int i = 0; i < nlocal; i++) nx += av->shape[i].poly.faces.size();
    ny = 5 + maxnv;
  } else {
    const int newton = force->newton_bond;
    for (int i = 0; i < nlocal; i++)
      for (int m = 0; m < atom->num_bond[i]; m++)
        if (atom->bond_type[i][m] > 0 && (newton || atom->tag[i] < atom->bond_atom[i][m]))
          nx += NPART;
    ny = 3 + PER_LINE;
  }
}

void FixGrainData::write_data_section_pack(int mth, double **buf)
{
  AtomVecGrain *av = avec();
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  double **x = atom->x;
  double **quat = atom->quat;
  int m = 0;
  if (mth == RECORDS) {
    FixBondHistory *hist = stored_history();
    const int newton = force->newton_bond;
    for (int i = 0; i < nlocal; i++)
      for (int j = 0; j < atom->num_bond[i]; j++) {
        if (atom->bond_type[i][j] <= 0 || !(newton || tag[i] < atom->bond_atom[i][j])) continue;
        for (int part = 0; part < NPART; part++, m++) {
          buf[m][0] = ubuf(tag[i]).d;
          buf[m][1] = ubuf(atom->bond_atom[i][j]).d;
          buf[m][2] = part;
          for (int k = 0; k < PER_LINE; k++)
            buf[m][3 + k] = k < part_size(part) ? hist->get_atom_value(i, j, LDEM::rec_file_index(PER_LINE * part + k)) : 0.0;
        }
      }
    return;
  }
  for (int i = 0; i < nlocal; i++) {
    const auto &shape = av->shape[i];
    const LDEM::Mat3 R = LDEM::quat_to_rotation(quat[i]);
    if (mth == GRAINS) {
      buf[m][0] = ubuf(tag[i]).d;
      for (int k = 0; k < 3; k++) buf[m][1 + k] = av->inertia[i][k];
      for (int k = 0; k < 4; k++) buf[m][4 + k] = quat[i][k];
      double a[3];
      av->axis_lab(i, a);
      for (int k = 0; k < 3; k++) buf[m][8 + k] = a[k];
      m++;
    } else if (mth == VERTICES) {
      for (int k = 0; k < (int) shape.poly.verts.size(); k++, m++) {
        const LDEM::Vec3 p = R * shape.poly.verts[k];
        buf[m][0] = ubuf(tag[i]).d;
        buf[m][1] = k;
        for (int d = 0; d < 3; d++) buf[m][2 + d] = x[i][d] + p[d];
      }
    } else {
      for (int k = 0; k < (int) shape.poly.faces.size(); k++, m++) {
        const auto &f = shape.poly.faces[k];
        buf[m][0] = ubuf(tag[i]).d;
        buf[m][1] = k;
        buf[m][2] = ubuf((tagint) f.tag).d;
        buf[m][3] = shape.h[k];
        buf[m][4] = f.v.size();
        for (int j = 0; j < (int) f.v.size(); j++) buf[m][5 + j] = f.v[j];
      }
    }
  }
}

void FixGrainData::write_data_section_keyword(int mth, FILE *fp)
{
  static const char *names[] = {"Grains", "Vertices", "Faces", "Bond Records"};
  utils::print(fp, "\n{}\n\n", names[mth]);
}

void FixGrainData::write_data_section(int mth, FILE *fp, int n, double **buf, int /*index*/)
{
  for (int m = 0; m < n; m++) {
    const tagint t = (tagint) ubuf(buf[m][0]).i;
    if (mth == GRAINS) {
      fmt::print(fp, "{}", t);
      for (int k = 1; k < 11; k++) fmt::print(fp, " {:.17g}", buf[m][k]);
      fputc('\n', fp);
    } else if (mth == VERTICES) {
      fmt::print(fp, "{} {} {:.17g} {:.17g} {:.17g}\n", t, (int) buf[m][1], buf[m][2], buf[m][3],
                 buf[m][4]);
    } else if (mth == RECORDS) {
      const int part = (int) buf[m][2];
      fmt::print(fp, "{} {} {}", t, (tagint) ubuf(buf[m][1]).i, part);
      for (int k = 0; k < part_size(part); k++) fmt::print(fp, " {:.17g}", buf[m][3 + k]);
      fputc('\n', fp);
    } else {
      const int nv = (int) buf[m][4];
      fmt::print(fp, "{} {} {} {:.17g} {}", t, (int) buf[m][1], (tagint) ubuf(buf[m][2]).i,
                 buf[m][3], nv);
      for (int j = 0; j < nv; j++) fmt::print(fp, " {}", (int) buf[m][5 + j]);
      fputc('\n', fp);
    }
  }
}
