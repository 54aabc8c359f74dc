/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   Geometry kernel: convex polyhedra and facets (see ldem_polyhedron.h).
------------------------------------------------------------------------- */

#include "ldem_polyhedron.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

using namespace LDEM;

/* ---------------------------------------------------------------------- */

ConvexPolyhedron ConvexPolyhedron::box(const Vec3 &lo, const Vec3 &hi)
{
  ConvexPolyhedron p;
  for (int k = 0; k < 8; k++)
    p.verts.emplace_back((k & 1) ? hi[0] : lo[0], (k & 2) ? hi[1] : lo[1], (k & 4) ? hi[2] : lo[2]);
  // counter-clockwise seen from outside
  p.faces = {{{0, 4, 6, 2}, -1}, {{1, 3, 7, 5}, -2}, {{0, 1, 5, 4}, -3},
             {{2, 6, 7, 3}, -4}, {{0, 2, 3, 1}, -5}, {{4, 5, 7, 6}, -6}};
  return p;
}

/* ---------------------------------------------------------------------- */

ConvexPolyhedron ConvexPolyhedron::prism(double cx, double cy, double rc, double zlo, double zhi,
                                         int nsides)
{
  ConvexPolyhedron p;
  const double dphi = 2.0 * M_PI / nsides;
  for (int k = 0; k < nsides; k++) {
    // vertices at half-angles so that the polygon is symmetric about the x axis
    const double phi = (k + 0.5) * dphi;
    p.verts.emplace_back(cx + rc * std::cos(phi), cy + rc * std::sin(phi), zlo);
  }
  for (int k = 0; k < nsides; k++) p.verts.emplace_back(p.verts[k][0], p.verts[k][1], zhi);
  Face bottom, top;
  bottom.tag = -5;
  top.tag = -6;
  for (int k = 0; k < nsides; k++) {
    bottom.v.push_back(nsides - 1 - k);
    top.v.push_back(nsides + k);
    const int k1 = (k + 1) % nsides;
    p.faces.push_back({{k, k1, nsides + k1, nsides + k}, -10});
  }
  p.faces.push_back(bottom);
  p.faces.push_back(top);
  return p;
}

/* ---------------------------------------------------------------------- */

bool ConvexPolyhedron::clip(const Vec3 &n, double d, std::int64_t tag, double eps)
{
  const int nv = verts.size();
  std::vector<double> dist(nv);
  bool any_out = false, any_in = false;
  for (int i = 0; i < nv; i++) {
    dist[i] = n.dot(verts[i]) - d;
    if (dist[i] > eps) any_out = true;
    if (dist[i] < -eps) any_in = true;
  }
  if (!any_out) return false;
  if (!any_in) {
    verts.clear();
    faces.clear();
    return true;
  }

  // side: -1 inside, 0 on the plane, +1 outside
  std::vector<int> side(nv);
  for (int i = 0; i < nv; i++) side[i] = dist[i] > eps ? 1 : (dist[i] < -eps ? -1 : 0);

  std::vector<Vec3> nverts;
  std::vector<int> remap(nv, -1);
  std::vector<int> onplane;    // indices (new numbering) of vertices on the cut plane
  for (int i = 0; i < nv; i++)
    if (side[i] <= 0) {
      remap[i] = nverts.size();
      nverts.push_back(verts[i]);
      if (side[i] == 0) onplane.push_back(remap[i]);
    }

  std::unordered_map<std::int64_t, int> edgecut;
  auto cut_vertex = [&](int a, int b) {
    const std::int64_t key = (std::int64_t) std::min(a, b) * nv + std::max(a, b);
    auto it = edgecut.find(key);
    if (it != edgecut.end()) return it->second;
    // interpolate from the inside vertex so both faces sharing the edge agree exactly
    const int in = side[a] < 0 ? a : b, out = side[a] < 0 ? b : a;
    const double lam = dist[in] / (dist[in] - dist[out]);
    nverts.push_back(verts[in] + lam * (verts[out] - verts[in]));
    const int id = nverts.size() - 1;
    edgecut.emplace(key, id);
    onplane.push_back(id);
    return id;
  };

  std::vector<Face> nfaces;
  for (const Face &f : faces) {
    Face g;
    g.tag = f.tag;
    const int m = f.v.size();
    for (int k = 0; k < m; k++) {
      const int a = f.v[k], b = f.v[(k + 1) % m];
      if (side[a] <= 0) g.v.push_back(remap[a]);
      if ((side[a] < 0 && side[b] > 0) || (side[a] > 0 && side[b] < 0)) g.v.push_back(cut_vertex(a, b));
    }
    if (g.v.size() >= 3) nfaces.push_back(std::move(g));
  }

  // the cap: on-plane vertices, ordered counter-clockwise around n
  std::sort(onplane.begin(), onplane.end());
  onplane.erase(std::unique(onplane.begin(), onplane.end()), onplane.end());
  if (onplane.size() >= 3) {
    Vec3 c = Vec3::Zero();
    for (int i : onplane) c += nverts[i];
    c /= onplane.size();
    Vec3 u = (std::abs(n[0]) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0)).cross(n).normalized();
    Vec3 w = n.cross(u);
    std::vector<std::pair<double, int>> ang;
    for (int i : onplane) {
      const Vec3 r = nverts[i] - c;
      ang.emplace_back(std::atan2(r.dot(w), r.dot(u)), i);
    }
    std::sort(ang.begin(), ang.end());
    Face cap;
    cap.tag = tag;
    for (auto &a : ang) cap.v.push_back(a.second);
    nfaces.push_back(std::move(cap));
  }

  verts = std::move(nverts);
  faces = std::move(nfaces);
  remove_small_faces(0.0);
  return true;
}

/* ---------------------------------------------------------------------- */

void ConvexPolyhedron::remove_small_faces(double min_area)
{
  if (min_area > 0.0) {
    std::vector<Face> keep;
    for (int f = 0; f < (int) faces.size(); f++)
      if (facet(f).area >= min_area) keep.push_back(faces[f]);
    faces = std::move(keep);
  }
  // compact vertices
  std::vector<int> used(verts.size(), -1);
  std::vector<Vec3> nverts;
  for (Face &f : faces)
    for (int &i : f.v) {
      if (used[i] < 0) {
        used[i] = nverts.size();
        nverts.push_back(verts[i]);
      }
      i = used[i];
    }
  verts = std::move(nverts);
}

/* ---------------------------------------------------------------------- */

FacetProperties LDEM::polygon_properties(const std::vector<Vec3> &loop)
{
  FacetProperties fp;
  const int m = loop.size();
  if (m < 3) return fp;
  const Vec3 &o = loop[0];
  Vec3 avec = Vec3::Zero();
  for (int k = 1; k + 1 < m; k++) {
    // triangle (o, a, b): area vector (a x b)/2
    const Vec3 a = loop[k] - o, b = loop[k + 1] - o;
    avec += a.cross(b);
  }
  const double twoA = avec.norm();
  if (twoA <= 0.0) return fp;
  fp.area = 0.5 * twoA;
  fp.normal = avec / twoA;
  // centroid: weight triangles by their signed area along n (robust for convex loops)
  Vec3 c = Vec3::Zero();
  double wsum = 0.0;
  for (int k = 1; k + 1 < m; k++) {
    const Vec3 a = loop[k] - o, b = loop[k + 1] - o;
    const double w = a.cross(b).dot(fp.normal);
    c += w * (a + b) / 3.0;
    wsum += w;
  }
  fp.centroid = o + c / wsum;

  // second moments in a provisional in-plane frame (u, v), about the centroid
  Vec3 u = (loop[1] - loop[0]);
  u -= u.dot(fp.normal) * fp.normal;
  u.normalize();
  const Vec3 v = fp.normal.cross(u);
  double Suu = 0.0, Svv = 0.0, Suv = 0.0;
  for (int k = 1; k + 1 < m; k++) {
    const Vec3 p0 = o - fp.centroid, p1 = loop[k] - fp.centroid, p2 = loop[k + 1] - fp.centroid;
    const double A = 0.5 * (p1 - p0).cross(p2 - p0).dot(fp.normal);
    const double x0 = p0.dot(u), x1 = p1.dot(u), x2 = p2.dot(u);
    const double y0 = p0.dot(v), y1 = p1.dot(v), y2 = p2.dot(v);
    const double sx = x0 + x1 + x2, sy = y0 + y1 + y2;
    Suu += A / 12.0 * (x0 * x0 + x1 * x1 + x2 * x2 + sx * sx);
    Svv += A / 12.0 * (y0 * y0 + y1 * y1 + y2 * y2 + sy * sy);
    Suv += A / 12.0 * (x0 * y0 + x1 * y1 + x2 * y2 + sx * sy);
  }
  // principal frame: s along the axis of the larger moment int s^2 dA
  const double phi = 0.5 * std::atan2(2.0 * Suv, Suu - Svv);
  const double c2 = std::cos(phi), s2 = std::sin(phi);
  fp.s = c2 * u + s2 * v;
  // deterministic sign: the largest component of s is positive
  int imax = 0;
  for (int i = 1; i < 3; i++)
    if (std::abs(fp.s[i]) > std::abs(fp.s[imax]) + 1e-12) imax = i;
  if (fp.s[imax] < 0.0) fp.s = -fp.s;
  fp.t = fp.normal.cross(fp.s);
  double Jss = 0.0, Jtt = 0.0, Jst = 0.0;
  {
    const double cs = fp.s.dot(u), ss = fp.s.dot(v), ct = fp.t.dot(u), st = fp.t.dot(v);
    Jss = cs * cs * Suu + 2 * cs * ss * Suv + ss * ss * Svv;
    Jtt = ct * ct * Suu + 2 * ct * st * Suv + st * st * Svv;
    Jst = cs * ct * Suu + (cs * st + ss * ct) * Suv + ss * st * Svv;
  }
  fp.Jss = Jss;
  fp.Jtt = Jtt;
  fp.Jst = Jst;
  return fp;
}

/* ---------------------------------------------------------------------- */

FacetProperties ConvexPolyhedron::facet(int f) const
{
  std::vector<Vec3> loop;
  loop.reserve(faces[f].v.size());
  for (int i : faces[f].v) loop.push_back(verts[i]);
  return polygon_properties(loop);
}

/* ---------------------------------------------------------------------- */

MassProperties ConvexPolyhedron::mass_properties() const
{
  MassProperties mp;
  if (verts.empty()) return mp;
  Vec3 o = Vec3::Zero();
  for (const Vec3 &p : verts) o += p;
  o /= verts.size();
  double V = 0.0;
  Vec3 S1 = Vec3::Zero();
  Mat3 S2 = Mat3::Zero();
  for (const Face &f : faces) {
    const int m = f.v.size();
    const Vec3 a = verts[f.v[0]] - o;
    for (int k = 1; k + 1 < m; k++) {
      const Vec3 b = verts[f.v[k]] - o, c = verts[f.v[k + 1]] - o;
      const double v6 = a.dot(b.cross(c));
      const double vol = v6 / 6.0;
      const Vec3 s = a + b + c;
      V += vol;
      S1 += vol * s / 4.0;
      S2 += vol / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  }
  mp.volume = V;
  if (V <= 0.0) return mp;
  const Vec3 cr = S1 / V;    // centroid relative to o
  mp.centroid = o + cr;
  const Mat3 C = S2 - V * cr * cr.transpose();    // int (x-c)(x-c)^T dV
  mp.inertia = C.trace() * Mat3::Identity() - C;
  return mp;
}

/* ---------------------------------------------------------------------- */

Vec3 ConvexPolyhedron::area_vector_sum() const
{
  Vec3 s = Vec3::Zero();
  for (int f = 0; f < (int) faces.size(); f++) {
    const FacetProperties fp = facet(f);
    s += fp.area * fp.normal;
  }
  return s;
}

double ConvexPolyhedron::inscribed_radius(const Vec3 &p) const
{
  double r = INFINITY;
  for (int f = 0; f < (int) faces.size(); f++) {
    const FacetProperties fp = facet(f);
    r = std::min(r, fp.normal.dot(fp.centroid - p));
  }
  return r;
}

double ConvexPolyhedron::max_distance(const Vec3 &p) const
{
  double r = 0.0;
  for (const Vec3 &v : verts) r = std::max(r, (v - p).norm());
  return r;
}

/* ---------------------------------------------------------------------- */

int ConvexPolyhedron::encoded_size() const
{
  int n = 2 + 3 * verts.size();
  for (const Face &f : faces) n += 2 + f.v.size();
  return n;
}

void ConvexPolyhedron::encode(std::vector<double> &out) const
{
  out.clear();
  out.reserve(encoded_size());
  out.push_back(verts.size());
  out.push_back(faces.size());
  for (const Vec3 &p : verts)
    for (int k = 0; k < 3; k++) out.push_back(p[k]);
  for (const Face &f : faces) {
    out.push_back((double) f.tag);
    out.push_back(f.v.size());
    for (int i : f.v) out.push_back(i);
  }
}

namespace {
// a count, index or tag stored as a double: finite, integral and within [lo, hi]
// (checked before the conversion, which is undefined behaviour out of range)
bool as_integer(double x, double lo, double hi, std::int64_t &out)
{
  if (!(x >= lo && x <= hi) || x != std::floor(x)) return false;
  out = (std::int64_t) x;
  return true;
}
}    // namespace

bool ConvexPolyhedron::decode(const double *buf, int n)
{
  verts.clear();
  faces.clear();
  auto bad = [this]() {
    verts.clear();
    faces.clear();
    return false;
  };
  if (!buf || n < 2) return false;
  std::int64_t nv, nf;
  if (!as_integer(buf[0], 0, (n - 2) / 3, nv)) return bad();
  if (!as_integer(buf[1], 0, (n - 2 - 3 * nv) / 5, nf)) return bad();    // a face takes >= 5
  int m = 2;
  verts.reserve(nv);
  for (int i = 0; i < nv; i++, m += 3) {
    if (!std::isfinite(buf[m]) || !std::isfinite(buf[m + 1]) || !std::isfinite(buf[m + 2]))
      return bad();
    verts.emplace_back(buf[m], buf[m + 1], buf[m + 2]);
  }
  faces.reserve(nf);
  for (int f = 0; f < nf; f++) {
    if (m + 2 > n) return bad();
    Face face;
    std::int64_t k;
    if (!as_integer(buf[m], -9007199254740992.0, 9007199254740992.0, face.tag)) return bad();
    if (!as_integer(buf[m + 1], 3, n - m - 2, k)) return bad();
    m += 2;
    face.v.reserve(k);
    for (int j = 0; j < k; j++) {
      std::int64_t idx;
      if (!as_integer(buf[m + j], 0, nv - 1, idx)) return bad();
      face.v.push_back((int) idx);
    }
    m += k;
    faces.push_back(std::move(face));
  }
  if (m != n) return bad();
  return true;
}

/* ---------------------------------------------------------------------- */

Vec3 LDEM::nucleus_from_faces(const ConvexPolyhedron &poly, const std::vector<double> &h)
{
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (int f = 0; f < (int) poly.faces.size(); f++) {
    const FacetProperties fp = poly.facet(f);
    if (!(fp.area > 0.0)) continue;
    A += fp.normal * fp.normal.transpose();
    b += fp.normal * (fp.normal.dot(fp.centroid) - 0.5 * h[f]);
  }
  return A.ldlt().solve(b);
}

/* ---------------------------------------------------------------------- */

PrincipalAxes LDEM::principal_axes(const Mat3 &inertia)
{
  Eigen::SelfAdjointEigenSolver<Mat3> es(inertia);
  PrincipalAxes pa;
  pa.moments = es.eigenvalues();
  pa.R = es.eigenvectors();
  // deterministic signs: largest component of each axis positive, then right-handed
  for (int k = 0; k < 3; k++) {
    Eigen::Index imax;
    pa.R.col(k).cwiseAbs().maxCoeff(&imax);
    if (pa.R(imax, k) < 0.0) pa.R.col(k) *= -1.0;
  }
  if (pa.R.determinant() < 0.0) pa.R.col(2) *= -1.0;
  return pa;
}

void LDEM::rotation_to_quat(const Mat3 &R, double q[4])
{
  Eigen::Quaterniond e(R);
  e.normalize();
  if (e.w() < 0.0) e.coeffs() *= -1.0;
  q[0] = e.w();
  q[1] = e.x();
  q[2] = e.y();
  q[3] = e.z();
}

Mat3 LDEM::quat_to_rotation(const double q[4])
{
  Eigen::Quaterniond e(q[0], q[1], q[2], q[3]);
  e.normalize();
  return e.toRotationMatrix();
}
