/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   dump grain/vtk (see dump_grain_vtk.h, doc/dump_grain_vtk.rst)
------------------------------------------------------------------------- */

#include "dump_grain_vtk.h"

#include "atom.h"
#include "atom_vec_grain.h"
#include "bond_rbsn_aniso.h"
#include "comm.h"
#include "compute.h"
#include "error.h"
#include "fix.h"
#include "fix_bond_history.h"
#include "force.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include "ldem_fracture.h"
#include "ldem_rbsn.h"
#include "ldem_record.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace LDEM;

/* ----------------------------------------------------------------------
   dump ID group grain/vtk N file*.pvtu keyword value ...
     stress computeID   a compute grain-stress: stress, principal stresses, cleavage columns
     split fixID        a fix cleavage-split: generation
     cracks yes|no      write the broken facets too (default yes)
------------------------------------------------------------------------- */

DumpGrainVTK::DumpGrainVTK(LAMMPS *_lmp, int narg, char **arg) :
    Dump(_lmp, narg, arg), id_stress(nullptr), id_split(nullptr), cstress(nullptr),
    fsplit(nullptr), cracks(1), avec(nullptr), bond(nullptr)
{
  const std::string name(filename);
  const std::size_t star = name.find('*');
  if (star == std::string::npos || name.size() < 5 || name.substr(name.size() - 5) != ".pvtu")
    error->all(FLERR, "Dump grain/vtk: the file name {} must contain '*' (the step) and end in "
               ".pvtu", name);
  if (name.find('%') != std::string::npos)
    error->all(FLERR, "Dump grain/vtk writes one piece per rank itself; remove '%' from {}", name);
  prefix = name.substr(0, star);
  suffix = name.substr(star + 1, name.size() - star - 1 - 5);
  clearstep = 1;

  int iarg = 5;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "stress") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "dump grain/vtk stress", error);
      delete[] id_stress;
      id_stress = utils::strdup(arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "split") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "dump grain/vtk split", error);
      delete[] id_split;
      id_split = utils::strdup(arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "cracks") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "dump grain/vtk cracks", error);
      cracks = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else
      error->all(FLERR, "Unknown dump grain/vtk keyword {} (known: stress split cracks)",
                 arg[iarg]);
  }
}

DumpGrainVTK::~DumpGrainVTK()
{
  delete[] id_stress;
  delete[] id_split;
}

int DumpGrainVTK::modify_param(int, char **)
{
  return 0;
}

void DumpGrainVTK::init_style()
{
  avec = dynamic_cast<AtomVecGrain *>(atom->style_match("grain"));
  if (!avec) error->all(FLERR, "Dump grain/vtk requires atom_style grain");
  bond = dynamic_cast<BondRBSNAniso *>(force->bond_match("rbsn/aniso"));
  if (cracks && !bond)
    error->all(FLERR, "Dump grain/vtk cracks yes requires bond_style rbsn/aniso (or use cracks no)");
  if (cracks && !bond->history())
    error->all(FLERR, "Dump grain/vtk cracks yes needs the bond records of bond_style rbsn/aniso, "
               "which exist from the first run on (use run 0 first, or cracks no)");
  cstress = nullptr;
  if (id_stress) {
    cstress = modify->get_compute_by_id(id_stress);
    if (!cstress || strcmp(cstress->style, "grain-stress") != 0)
      error->all(FLERR, "Dump grain/vtk stress: {} is not a compute grain-stress", id_stress);
    // write_dump after a run meets computes LAMMPS has not initialized yet; the dump
    // invokes this one itself, so it initializes it (its init only looks up styles)
    cstress->init();
  }
  fsplit = nullptr;
  if (id_split) {
    fsplit = modify->get_fix_by_id(id_split);
    if (!fsplit || strcmp(fsplit->style, "cleavage-split") != 0)
      error->all(FLERR, "Dump grain/vtk split: {} is not a fix cleavage-split", id_split);
  }
}

/* ---------------------------------------------------------------------- */

std::string DumpGrainVTK::piece_name(bigint step, const char *kind, int proc,
                                     bool with_dir) const
{
  std::string base = fmt::format("{}{}{}{}", prefix, step, suffix, kind);
  if (proc >= 0) base += fmt::format("_{}", proc);
  base += proc >= 0 ? ".vtu" : ".pvtu";
  if (!with_dir) {
    const std::size_t slash = base.rfind('/');
    if (slash != std::string::npos) base = base.substr(slash + 1);
  }
  return base;
}

void DumpGrainVTK::write()
{
  const bigint step = update->ntimestep;
  if (cstress && cstress->invoked_peratom != step) cstress->compute_peratom();
  write_grains(step);
  if (me == 0) write_index(step, "", true);
  if (cracks) {
    write_cracks(step);
    if (me == 0) write_index(step, "_cracks", false);
  }
}

/* ---------------------------------------------------------------------- */

namespace {

FILE *open_piece(const std::string &name, Error *error)
{
  FILE *fp = fopen(name.c_str(), "w");
  if (!fp) error->one(FLERR, "Dump grain/vtk cannot open {}: {}", name, utils::getsyserror());
  return fp;
}

template <typename T> void data_array(FILE *fp, const char *type, const char *name, int ncomp,
                                      const std::vector<T> &v, const char *fmtspec)
{
  fmt::print(fp, "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n",
             type, name, ncomp);
  for (std::size_t k = 0; k < v.size(); k++) {
    fmt::print(fp, fmt::runtime(fmtspec), v[k]);
    fputc((k + 1) % 12 == 0 ? '\n' : ' ', fp);
  }
  fmt::print(fp, "\n</DataArray>\n");
}

// the piece up to its cell arrays: header, points, connectivity, offsets, cell types
void begin_piece(FILE *fp, const std::vector<double> &pts, const std::vector<long> &conn,
                 const std::vector<long> &offs, const std::vector<int> &types)
{
  fmt::print(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" "
                 "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n"
                 "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n<Points>\n",
             pts.size() / 3, offs.size());
  data_array(fp, "Float64", "Points", 3, pts, "{:.10g}");
  fmt::print(fp, "</Points>\n<Cells>\n");
  data_array(fp, "Int64", "connectivity", 1, conn, "{}");
  data_array(fp, "Int64", "offsets", 1, offs, "{}");
  data_array(fp, "UInt8", "types", 1, types, "{}");
}

}    // namespace

void DumpGrainVTK::write_grains(bigint step)
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double **x = atom->x;
  std::vector<double> pts;
  std::vector<long> conn, offs, faces, faceoffs, ids;
  std::vector<int> types;
  std::vector<double> stress, principal, cleav, gen;
  const int ncol = cstress ? cstress->size_peratom_cols : 0;
  double **sa = cstress ? cstress->array_atom : nullptr;
  double **pa = fsplit ? fsplit->array_atom : nullptr;
  long npts = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const auto &poly = avec->shape[i].poly;
    double R[9];
    rbsn::quat_to_mat(atom->quat[i], R);
    const long first = npts;
    for (const Vec3 &v : poly.verts) {
      double p[3];
      rbsn::matvec(R, v.data(), p);
      for (int k = 0; k < 3; k++) pts.push_back(x[i][k] + p[k]);
      conn.push_back(npts++);
    }
    offs.push_back((long) conn.size());
    faces.push_back((long) poly.faces.size());
    for (const auto &f : poly.faces) {
      faces.push_back((long) f.v.size());
      for (int v : f.v) faces.push_back(first + v);
    }
    faceoffs.push_back((long) faces.size());
    ids.push_back((long) atom->tag[i]);
    types.push_back(atom->type[i]);
    if (sa) {
      for (int k = 0; k < 6; k++) stress.push_back(sa[i][k]);
      for (int k = 6; k < 9; k++) principal.push_back(sa[i][k]);
      if (ncol >= 12)
        for (int k = 9; k < 12; k++) cleav.push_back(sa[i][k]);
    }
    if (pa) gen.push_back(pa[i][0]);
  }
  FILE *fp = open_piece(piece_name(step, "", me, true), error);
  begin_piece(fp, pts, conn, offs, std::vector<int>(ids.size(), 42));    // VTK_POLYHEDRON
  data_array(fp, "Int64", "faces", 1, faces, "{}");
  data_array(fp, "Int64", "faceoffsets", 1, faceoffs, "{}");
  fmt::print(fp, "</Cells>\n<CellData Scalars=\"id\">\n");
  data_array(fp, "Int64", "id", 1, ids, "{}");
  data_array(fp, "Int32", "type", 1, types, "{}");
  if (sa) {
    data_array(fp, "Float64", "stress", 6, stress, "{:.8g}");
    data_array(fp, "Float64", "principal_stress", 3, principal, "{:.8g}");
    if (ncol >= 12) data_array(fp, "Float64", "cleavage_sn_tau_utilization", 3, cleav, "{:.8g}");
  }
  if (pa) data_array(fp, "Float64", "generation", 1, gen, "{:g}");
  fmt::print(fp, "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
  fclose(fp);
}

/* ----------------------------------------------------------------------
   broken facets: the face polygon of a grain that holds it (local grains
   carry their polyhedra), else an equal-area hexagon at the facet points
------------------------------------------------------------------------- */

void DumpGrainVTK::write_cracks(bigint step)
{
  std::vector<double> pts;
  std::vector<long> conn, offs, id1, id2;
  std::vector<int> mode, types;
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  tagint *tag = atom->tag;
  double **x = atom->x;
  const int newton = force->newton_bond;
  int **bondlist = neighbor->bondlist;
  double **bondstore = bond->history() ? bond->history()->bondstore : nullptr;
  long npts = 0;
  for (int n = 0; bondstore && n < neighbor->nbondlist; n++) {
    if (bondlist[n][2] <= 0) continue;
    const double *rec = bondstore[n];
    if (rec[REC_STATE] == BOND_INTACT) continue;
    int a = bondlist[n][0], b = bondlist[n][1];
    if (!(mask[a] & mask[b] & groupbit)) continue;
    record::order_ends(tag, a, b);
    if (!newton && a >= nlocal) continue;    // listed on both ranks: write it where A lives
    std::vector<double> loop;
    for (int side = 0; side < 2 && loop.empty(); side++) {
      const int i = side ? b : a, j = side ? a : b;
      if (i >= nlocal) continue;
      const auto &poly = avec->shape[i].poly;
      for (const auto &f : poly.faces)
        if (f.tag == tag[j]) {
          double R[9];
          rbsn::quat_to_mat(atom->quat[i], R);
          for (int v : f.v) {
            double p[3];
            rbsn::matvec(R, poly.verts[v].data(), p);
            for (int k = 0; k < 3; k++) loop.push_back(x[i][k] + p[k]);
          }
          break;
        }
    }
    if (loop.empty()) {
      double Ra[9], Rb[9];
      rbsn::quat_to_mat(atom->quat[a], Ra);
      rbsn::quat_to_mat(atom->quat[b], Rb);
      FacetKinematics fk;
      facet_kinematics(rec, x[a], x[b], Ra, Rb, fk);
      // regular hexagon of the facet's area: A = (3 sqrt 3 / 2) r^2
      const double r = sqrt(2.0 * rec[REC_AREA] / (3.0 * sqrt(3.0)));
      for (int q = 0; q < 6; q++) {
        const double ph = q * M_PI / 3.0, c = cos(ph) * r, s = sin(ph) * r;
        for (int k = 0; k < 3; k++) loop.push_back(x[a][k] + fk.lA[k] + c * fk.sl[k] + s * fk.tl[k]);
      }
    }
    for (std::size_t k = 0; k < loop.size(); k += 3) {
      for (int d = 0; d < 3; d++) pts.push_back(loop[k + d]);
      conn.push_back(npts++);
    }
    offs.push_back((long) conn.size());
    id1.push_back((long) tag[a]);
    id2.push_back((long) tag[b]);
    mode.push_back((int) rec[REC_STATE]);
    types.push_back(7);    // VTK_POLYGON
  }
  FILE *fp = open_piece(piece_name(step, "_cracks", me, true), error);
  begin_piece(fp, pts, conn, offs, types);
  fmt::print(fp, "</Cells>\n<CellData Scalars=\"mode\">\n");
  data_array(fp, "Int32", "mode", 1, mode, "{}");
  data_array(fp, "Int64", "id1", 1, id1, "{}");
  data_array(fp, "Int64", "id2", 1, id2, "{}");
  fmt::print(fp, "</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
  fclose(fp);
}

/* ---------------------------------------------------------------------- */

void DumpGrainVTK::write_index(bigint step, const char *kind, bool grains)
{
  FILE *fp = open_piece(piece_name(step, kind, -1, true), error);
  fmt::print(fp, "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" "
                 "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
                 "<PUnstructuredGrid GhostLevel=\"0\">\n<PPoints>\n"
                 "<PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n</PPoints>\n");
  if (grains) {
    fmt::print(fp, "<PCellData Scalars=\"id\">\n<PDataArray type=\"Int64\" Name=\"id\"/>\n"
                   "<PDataArray type=\"Int32\" Name=\"type\"/>\n");
    if (cstress) {
      fmt::print(fp, "<PDataArray type=\"Float64\" Name=\"stress\" NumberOfComponents=\"6\"/>\n"
                     "<PDataArray type=\"Float64\" Name=\"principal_stress\" NumberOfComponents=\"3\"/>\n");
      if (cstress->size_peratom_cols >= 12)
        fmt::print(fp, "<PDataArray type=\"Float64\" Name=\"cleavage_sn_tau_utilization\" "
                       "NumberOfComponents=\"3\"/>\n");
    }
    if (fsplit) fmt::print(fp, "<PDataArray type=\"Float64\" Name=\"generation\"/>\n");
  } else
    fmt::print(fp, "<PCellData Scalars=\"mode\">\n<PDataArray type=\"Int32\" Name=\"mode\"/>\n"
                   "<PDataArray type=\"Int64\" Name=\"id1\"/>\n<PDataArray type=\"Int64\" Name=\"id2\"/>\n");
  fmt::print(fp, "</PCellData>\n");
  for (int p = 0; p < nprocs; p++)
    fmt::print(fp, "<Piece Source=\"{}\"/>\n", piece_name(step, kind, p, false));
  fmt::print(fp, "</PUnstructuredGrid>\n</VTKFile>\n");
  fclose(fp);
}
