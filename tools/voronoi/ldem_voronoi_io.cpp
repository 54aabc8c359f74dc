/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   ldem-voronoi: grain properties, bonds, summary, data-file and VTK writers.
------------------------------------------------------------------------- */

#include "ldem_voronoi.h"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include <sys/resource.h>

using namespace LDEM;
using namespace LDEM::Voronoi;

/* ---------------------------------------------------------------------- */

Vec3 LDEM::Voronoi::cleavage_from_dip(double dip_deg, double dipdir_deg)
{
  const double d = dip_deg * M_PI / 180.0, w = dipdir_deg * M_PI / 180.0;
  return Vec3(std::sin(d) * std::cos(w), std::sin(d) * std::sin(w), std::cos(d));
}

Vec3 LDEM::Voronoi::cleavage_from_axis_angle(char axis, double theta_deg)
{
  const double t = theta_deg * M_PI / 180.0;
  if (axis == 'x') return Vec3(0.0, -std::sin(t), std::cos(t));    // R_x(t) e_z
  if (axis == 'y') return Vec3(std::sin(t), 0.0, std::cos(t));     // R_y(t) e_z
  throw std::runtime_error("ldem-voronoi: cleavage axis must be x or y");
}

/* ---------------------------------------------------------------------- */

std::vector<Grain> LDEM::Voronoi::make_grains(const Tessellation &tess, const GrainOptions &opt)
{
  const int n = tess.cells.size();
  std::vector<Grain> g(n);
  for (int i = 0; i < n; i++) {
    const ConvexPolyhedron &c = tess.cells[i];
    const MassProperties mp = c.mass_properties();
    Grain &gr = g[i];
    gr.volume = mp.volume;
    gr.mass = opt.density * mp.volume;
    gr.x = mp.centroid;
    const PrincipalAxes pa = principal_axes(opt.density * mp.inertia);
    gr.moments = pa.moments;
    rotation_to_quat(pa.R, gr.q);
    gr.radius = c.inscribed_radius(mp.centroid);
    gr.cleavage = opt.cleavage.normalized();
    gr.h.resize(c.faces.size());
    const Vec3 &xi = tess.seeds[i];
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const std::int64_t j = c.faces[f].tag;
      if (j > 0)
        gr.h[f] = tess.domain.minimum_image(tess.seeds[j - 1] - xi).norm();
      else {
        const FacetProperties fp = c.facet(f);
        gr.h[f] = 2.0 * fp.normal.dot(fp.centroid - xi);
      }
    }
  }

  // cleavage scatter: uniform on the spherical cap of half-angle DEG about the normal
  if (opt.cleavage_scatter_deg > 0.0) {
    std::mt19937_64 rng(opt.seed ^ 0x9e3779b97f4a7c15ULL);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const Vec3 a = opt.cleavage.normalized();
    const Vec3 u = (std::abs(a[0]) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0)).cross(a).normalized();
    const Vec3 w = a.cross(u);
    const double cmin = std::cos(opt.cleavage_scatter_deg * M_PI / 180.0);
    for (int i = 0; i < n; i++) {
      const double ct = 1.0 - (1.0 - cmin) * U(rng);
      const double st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
      const double phi = 2.0 * M_PI * U(rng);
      g[i].cleavage = (ct * a + st * (std::cos(phi) * u + std::sin(phi) * w)).normalized();
    }
  }

  // types: exact counts (largest remainder) of the fractions, randomly assigned
  if (opt.ntypes > 1) {
    std::vector<double> f = opt.type_fractions;
    if (f.empty()) f.assign(opt.ntypes, 1.0);
    if ((int) f.size() != opt.ntypes)
      throw std::runtime_error("ldem-voronoi: need one type fraction per type");
    const double fs = std::accumulate(f.begin(), f.end(), 0.0);
    std::vector<int> cnt(opt.ntypes);
    std::vector<std::pair<double, int>> rem;
    int tot = 0;
    for (int t = 0; t < opt.ntypes; t++) {
      const double x = f[t] / fs * n;
      cnt[t] = (int) std::floor(x);
      tot += cnt[t];
      rem.emplace_back(-(x - cnt[t]), t);
    }
    std::sort(rem.begin(), rem.end());
    for (int k = 0; tot < n; k++, tot++) cnt[rem[k % opt.ntypes].second]++;
    std::vector<int> types;
    for (int t = 0; t < opt.ntypes; t++) types.insert(types.end(), cnt[t], t + 1);
    std::mt19937_64 rng(opt.seed ^ 0xd1b54a32d192ed03ULL);
    // Fisher-Yates with our own index draw (std::shuffle is implementation-defined)
    for (int i = n - 1; i > 0; i--) {
      const int j = (int) (rng() % (std::uint64_t) (i + 1));
      std::swap(types[i], types[j]);
    }
    for (int i = 0; i < n; i++) g[i].type = types[i];
  }
  return g;
}

std::vector<Bond> LDEM::Voronoi::make_bonds(const Tessellation &tess)
{
  std::vector<Bond> b;
  for (int i = 0; i < (int) tess.cells.size(); i++)
    for (const auto &f : tess.cells[i].faces)
      if (f.tag > i + 1) b.push_back({i + 1, (int) f.tag});
  std::sort(b.begin(), b.end(), [](const Bond &x, const Bond &y) {
    return x.i < y.i || (x.i == y.i && x.j < y.j);
  });
  return b;
}

/* ---------------------------------------------------------------------- */

Summary LDEM::Voronoi::summarize(const Tessellation &tess, const std::vector<Grain> &grains)
{
  Summary s;
  const int n = tess.cells.size();
  s.grains = n;
  s.exact_volume = tess.domain.exact_volume();
  s.polyhedron_volume = tess.domain.polyhedron_volume();
  s.area_min = s.h_min = INFINITY;
  s.area_max = s.h_max = 0.0;
  double asum = 0.0, hsum = 0.0;
  for (int i = 0; i < n; i++) {
    const ConvexPolyhedron &c = tess.cells[i];
    s.volume += grains[i].volume;
    s.vertices += c.verts.size();
    s.faces += c.faces.size();
    Vec3 av = Vec3::Zero();
    double atot = 0.0;
    for (int f = 0; f < (int) c.faces.size(); f++) {
      const FacetProperties fp = c.facet(f);
      av += fp.area * fp.normal;
      atot += fp.area;
      if (c.faces[f].tag > i + 1) {
        s.bonds++;
        asum += fp.area;
        hsum += grains[i].h[f];
        s.area_min = std::min(s.area_min, fp.area);
        s.area_max = std::max(s.area_max, fp.area);
        s.h_min = std::min(s.h_min, grains[i].h[f]);
        s.h_max = std::max(s.h_max, grains[i].h[f]);
      }
    }
    if (atot > 0.0) s.max_area_vector_rel = std::max(s.max_area_vector_rel, av.norm() / atot);
  }
  if (s.bonds) {
    s.area_mean = asum / s.bonds;
    s.h_mean = hsum / s.bonds;
  } else
    s.area_min = s.h_min = 0.0;
  s.mean_bonds = n ? 2.0 * s.bonds / n : 0.0;
  s.volume_rel_error = (s.volume - s.exact_volume) / s.exact_volume;
  s.polyhedron_rel_error = (s.volume - s.polyhedron_volume) / s.polyhedron_volume;
  return s;
}

/* ---------------------------------------------------------------------- */
// a buffered text writer; doubles as %.17g (std::to_chars gives the same
// characters as printf in the C locale, faster)

namespace {
class Writer {
 public:
  explicit Writer(FILE *fp) : fp_(fp) { buf_.reserve(1 << 20); }
  ~Writer() { flush(); }
  Writer &str(const char *s)
  {
    buf_.append(s);
    return *this;
  }
  Writer &str(const std::string &s)
  {
    buf_.append(s);
    return *this;
  }
  Writer &num(double x)
  {
    char b[40];
    auto r = std::to_chars(b, b + sizeof(b), x, std::chars_format::general, 17);
    buf_.append(b, r.ptr);
    return *this;
  }
  Writer &num(long long x)
  {
    char b[24];
    auto r = std::to_chars(b, b + sizeof(b), x);
    buf_.append(b, r.ptr);
    return *this;
  }
  Writer &num(int x) { return num((long long) x); }
  Writer &sp()
  {
    buf_.push_back(' ');
    return *this;
  }
  // end a line: checks the LAMMPS read_data line limit
  Writer &nl()
  {
    const std::size_t len = buf_.size() - line_start_;
    max_line_ = std::max(max_line_, len);
    buf_.push_back('\n');
    if (buf_.size() > (1u << 20)) flush();
    line_start_ = buf_.size();
    return *this;
  }
  void flush()
  {
    if (!buf_.empty()) {
      if (std::fwrite(buf_.data(), 1, buf_.size(), fp_) != buf_.size()) ok_ = false;
      buf_.clear();
    }
    line_start_ = 0;
  }
  bool ok() const { return ok_; }
  std::size_t max_line() const { return max_line_; }

 private:
  FILE *fp_;
  std::string buf_;
  std::size_t line_start_ = 0, max_line_ = 0;
  bool ok_ = true;
};
}    // namespace

bool LDEM::Voronoi::write_data(const std::string &file, const std::string &cmdline,
                               const Tessellation &tess, const std::vector<Grain> &grains,
                               std::string &err)
{
  FILE *fp = std::fopen(file.c_str(), "w");
  if (!fp) {
    err = "cannot open '" + file + "' for writing: " + std::strerror(errno);
    return false;
  }
  const int n = tess.cells.size();
  const std::vector<Bond> bonds = make_bonds(tess);
  long long nverts = 0, nfaces = 0;
  int ntypes = 1;
  for (int i = 0; i < n; i++) {
    nverts += tess.cells[i].verts.size();
    nfaces += tess.cells[i].faces.size();
    ntypes = std::max(ntypes, grains[i].type);
  }
  std::size_t maxline = 0;
  {
    Writer w(fp);
    std::string title = "LDEM grains: " + cmdline;
    if (title.size() > 250) title = title.substr(0, 246) + " ...";
    w.str(title).nl();
    w.str("# read with:").nl();
    w.str("#   atom_style grain").nl();
    if (tess.domain.any_periodic()) {
      std::string bnd = "#   boundary";
      for (int k = 0; k < 3; k++) bnd += tess.domain.periodic[k] ? " p" : " s";
      w.str(bnd + "    (this specimen is periodic)").nl();
    }
    w.str("#   read_data FILE fix LDEM_GRAINS NULL Grains fix LDEM_GRAINS vertices Vertices fix "
          "LDEM_GRAINS faces Faces")
        .nl();
    w.nl();
    w.num(n).str(" atoms").nl();
    w.num(ntypes).str(" atom types").nl();
    w.num((long long) bonds.size()).str(" bonds").nl();
    w.str("1 bond types").nl();
    w.num(nverts).str(" vertices").nl();
    w.num(nfaces).str(" faces").nl();
    w.nl();
    const Vec3 lo = tess.domain.bbox_lo(), hi = tess.domain.bbox_hi();
    const char *names[3] = {" xlo xhi", " ylo yhi", " zlo zhi"};
    for (int k = 0; k < 3; k++) {
      // periodic directions: exactly one period (LAMMPS' box is the period)
      const double ext = tess.domain.periodic[k] ? 0.0 : hi[k] - lo[k];
      w.num(lo[k] - 0.05 * ext).sp().num(hi[k] + 0.05 * ext).str(names[k]).nl();
    }
    w.nl();

    w.str("Atoms # grain").nl().nl();
    for (int i = 0; i < n; i++) {
      const Grain &g = grains[i];
      w.num(i + 1).sp().num(g.type).sp().num(g.volume).sp().num(g.mass).sp().num(g.radius);
      for (int k = 0; k < 3; k++) w.sp().num(g.x[k]);
      w.nl();
    }
    w.nl().str("Bonds").nl().nl();
    for (int b = 0; b < (int) bonds.size(); b++)
      w.num(b + 1).str(" 1 ").num(bonds[b].i).sp().num(bonds[b].j).nl();
    w.nl().str("Grains").nl().nl();
    for (int i = 0; i < n; i++) {
      const Grain &g = grains[i];
      w.num(i + 1);
      for (int k = 0; k < 3; k++) w.sp().num(g.moments[k]);
      for (int k = 0; k < 4; k++) w.sp().num(g.q[k]);
      for (int k = 0; k < 3; k++) w.sp().num(g.cleavage[k]);
      w.nl();
    }
    w.nl().str("Vertices").nl().nl();
    for (int i = 0; i < n; i++) {
      const auto &c = tess.cells[i];
      for (int k = 0; k < (int) c.verts.size(); k++) {
        w.num(i + 1).sp().num(k);
        for (int a = 0; a < 3; a++) w.sp().num(c.verts[k][a]);
        w.nl();
      }
    }
    w.nl().str("Faces").nl().nl();
    for (int i = 0; i < n; i++) {
      const auto &c = tess.cells[i];
      for (int f = 0; f < (int) c.faces.size(); f++) {
        const auto &face = c.faces[f];
        w.num(i + 1).sp().num(f).sp().num((long long) face.tag).sp().num(grains[i].h[f]).sp().num(
            (int) face.v.size());
        for (int v : face.v) w.sp().num(v);
        w.nl();
      }
    }
    w.flush();
    maxline = w.max_line();
    if (!w.ok()) {
      std::fclose(fp);
      err = "write error on '" + file + "'";
      return false;
    }
  }
  if (std::fclose(fp) != 0) {
    err = "write error on '" + file + "'";
    return false;
  }
  if (maxline >= 254) {
    err = "'" + file + "' has a line of " + std::to_string(maxline) +
          " characters (read_data accepts < 254)";
    return false;
  }
  return true;
}

/* ---------------------------------------------------------------------- */

bool LDEM::Voronoi::write_vtk(const std::string &file, const Tessellation &tess,
                              const std::vector<Grain> &grains, std::string &err)
{
  FILE *fp = std::fopen(file.c_str(), "w");
  if (!fp) {
    err = "cannot open '" + file + "' for writing: " + std::strerror(errno);
    return false;
  }
  const int n = tess.cells.size();
  long long npts = 0;
  for (const auto &c : tess.cells) npts += c.verts.size();
  {
    Writer w(fp);
    w.str("<?xml version=\"1.0\"?>").nl();
    w.str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">")
        .nl();
    w.str("<UnstructuredGrid>").nl();
    w.str("<Piece NumberOfPoints=\"").num(npts).str("\" NumberOfCells=\"").num(n).str("\">").nl();
    w.str("<Points>").nl();
    w.str("<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">").nl();
    for (const auto &c : tess.cells)
      for (const Vec3 &p : c.verts) w.num(p[0]).sp().num(p[1]).sp().num(p[2]).nl();
    w.str("</DataArray>").nl().str("</Points>").nl();
    w.str("<Cells>").nl();
    w.str("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">").nl();
    long long base = 0;
    for (const auto &c : tess.cells) {
      for (int k = 0; k < (int) c.verts.size(); k++) {
        if (k) w.sp();
        w.num(base + k);
      }
      w.nl();
      base += c.verts.size();
    }
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">").nl();
    base = 0;
    for (const auto &c : tess.cells) {
      base += c.verts.size();
      w.num(base).nl();
    }
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">").nl();
    for (int i = 0; i < n; i++) w.str("42").nl();
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"Int64\" Name=\"faces\" format=\"ascii\">").nl();
    base = 0;
    std::vector<long long> foff;
    long long fpos = 0;
    for (const auto &c : tess.cells) {
      w.num((int) c.faces.size());
      fpos++;
      for (const auto &f : c.faces) {
        w.sp().num((int) f.v.size());
        for (int v : f.v) w.sp().num(base + v);
        fpos += 1 + f.v.size();
      }
      w.nl();
      foff.push_back(fpos);
      base += c.verts.size();
    }
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"Int64\" Name=\"faceoffsets\" format=\"ascii\">").nl();
    for (long long o : foff) w.num(o).nl();
    w.str("</DataArray>").nl();
    w.str("</Cells>").nl();
    w.str("<CellData Scalars=\"grain_id\">").nl();
    w.str("<DataArray type=\"Int32\" Name=\"grain_id\" format=\"ascii\">").nl();
    for (int i = 0; i < n; i++) w.num(i + 1).nl();
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"Int32\" Name=\"type\" format=\"ascii\">").nl();
    for (int i = 0; i < n; i++) w.num(grains[i].type).nl();
    w.str("</DataArray>").nl();
    w.str("<DataArray type=\"Float64\" Name=\"volume\" format=\"ascii\">").nl();
    for (int i = 0; i < n; i++) w.num(grains[i].volume).nl();
    w.str("</DataArray>").nl();
    w.str("</CellData>").nl();
    w.str("</Piece>").nl().str("</UnstructuredGrid>").nl().str("</VTKFile>").nl();
    w.flush();
    if (!w.ok()) {
      std::fclose(fp);
      err = "write error on '" + file + "'";
      return false;
    }
  }
  if (std::fclose(fp) != 0) {
    err = "write error on '" + file + "'";
    return false;
  }
  return true;
}

double LDEM::Voronoi::peak_rss_mb()
{
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;    // Linux: kB
}
