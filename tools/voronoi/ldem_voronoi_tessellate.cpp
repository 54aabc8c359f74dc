/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   ldem-voronoi: domains, seeds and the bounded Voronoi tessellation.

   The Delaunay triangulation (CGAL) gives each seed its neighbours; the
   cell of seed i is the domain clipped by the bisector half-space of every
   neighbour j, nearest first, stopping as soon as the next bisector is
   farther from the seed than the cell's farthest vertex (it cannot cut).
   The clipping uses FastCell, an allocation-free copy of
   ConvexPolyhedron::clip (same eps rule, same arithmetic, same vertex and
   face order); the cells are converted to ConvexPolyhedron once at the end.
   For the cylinder the cell starts as a box around the prism and only the
   prism side planes that can reach the cell are applied (after the
   bisectors), which gives the same cell as clipping ConvexPolyhedron::prism
   up to round-off.  Each cell depends on its seed and neighbours only, so
   the output does not depend on the number of threads.
------------------------------------------------------------------------- */

#include "ldem_voronoi.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

using namespace LDEM;
using namespace LDEM::Voronoi;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int nthreads(int requested)
{
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw ? (int) hw : 1;
}

// run f(begin, end) over [0, n) in chunks on nt threads; rethrows the first exception
void parallel_for(int n, int nt, const std::function<void(int, int, int)> &f)
{
  const int chunk = 64;
  if (nt <= 1 || n < 2 * chunk) {
    f(0, n, 0);
    return;
  }
  std::atomic<int> next(0);
  std::exception_ptr err;
  std::mutex mtx;
  auto worker = [&](int tid) {
    try {
      for (;;) {
        const int b = next.fetch_add(chunk);
        if (b >= n) break;
        f(b, std::min(n, b + chunk), tid);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mtx);
      if (!err) err = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < nt; t++) pool.emplace_back(worker, t);
  worker(0);
  for (auto &th : pool) th.join();
  if (err) std::rethrow_exception(err);
}

/* ----------------------------------------------------------------------
   FastCell: a convex polyhedron in flat arrays with reusable scratch
   buffers.  clip() reproduces ConvexPolyhedron::clip exactly.
------------------------------------------------------------------------- */

class FastCell {
 public:
  std::vector<Vec3> v;
  std::vector<int> idx;    // face loops, concatenated
  std::vector<int> beg;    // face f = idx[beg[f] .. beg[f+1])
  std::vector<std::int64_t> tag;

  int nfaces() const { return (int) tag.size(); }

  void set(const ConvexPolyhedron &p)
  {
    v = p.verts;
    idx.clear();
    beg.assign(1, 0);
    tag.clear();
    for (const auto &f : p.faces) {
      idx.insert(idx.end(), f.v.begin(), f.v.end());
      beg.push_back(idx.size());
      tag.push_back(f.tag);
    }
  }

  void get(ConvexPolyhedron &p) const
  {
    p.verts = v;
    p.faces.resize(tag.size());
    for (int f = 0; f < nfaces(); f++) {
      p.faces[f].tag = tag[f];
      p.faces[f].v.assign(idx.begin() + beg[f], idx.begin() + beg[f + 1]);
    }
  }

  double max_dist(const Vec3 &p) const
  {
    double r2 = 0.0;
    for (const Vec3 &q : v) r2 = std::max(r2, (q - p).squaredNorm());
    return std::sqrt(r2);
  }

  /* the cell as tetrahedra (o, a, b, c) from its vertex mean o, one per triangle of
     each face's fan; fn(o, a, b, c, vol) gets the corners relative to o.  Returns o. */
  template <class F> Vec3 for_each_tetrahedron(F &&fn) const
  {
    Vec3 o = Vec3::Zero();
    for (const Vec3 &p : v) o += p;
    o /= v.size();
    for (int f = 0; f < nfaces(); f++) {
      const int b = beg[f], m = beg[f + 1] - b;
      const Vec3 a = v[idx[b]] - o;
      for (int k = 1; k + 1 < m; k++) {
        const Vec3 bb = v[idx[b + k]] - o, cc = v[idx[b + k + 1]] - o;
        fn(o, a, bb, cc, a.dot(bb.cross(cc)) / 6.0);
      }
    }
    return o;
  }

  void volume_centroid(double &V, Vec3 &c) const
  {
    V = 0.0;
    c.setZero();
    if (v.empty()) return;
    Vec3 S1 = Vec3::Zero();
    const Vec3 o = for_each_tetrahedron([&](const Vec3 &, const Vec3 &a, const Vec3 &bb,
                                            const Vec3 &cc, double vol) {
      V += vol;
      S1 += vol * (a + bb + cc) / 4.0;
    });
    c = V > 0.0 ? Vec3(o + S1 / V) : o;
  }

  /* the centroid weighted by g.lloyd_weight: the tetrahedra of for_each_tetrahedron,
     each with the symmetric 4-point degree-2 rule (points b (p0+p1+p2+p3) + (a-b) p_k,
     weights V/4), which is exact when the weight is linear over the tetrahedron.  A
     cell has ~50 such tetrahedra, so the weight varies by a few per cent over one of
     them even in a steep grading. */
  void weighted_centroid(const Grading &g, double &M, Vec3 &c) const
  {
    M = 0.0;
    c.setZero();
    if (v.empty()) return;
    const double qa = 0.5854101966249685, qb = 0.1381966011250105;    // (5 +- 3 sqrt5)/20, (5 - sqrt5)/20
    Vec3 S1 = Vec3::Zero();
    const Vec3 o = for_each_tetrahedron([&](const Vec3 &apex, const Vec3 &a, const Vec3 &bb,
                                            const Vec3 &cc, double vol) {
      const Vec3 sum = qb * (a + bb + cc);    // + qb * 0 for the apex o
      const Vec3 q[4] = {sum, sum + (qa - qb) * a, sum + (qa - qb) * bb, sum + (qa - qb) * cc};
      for (const Vec3 &x : q) {
        const double w = 0.25 * vol * g.lloyd_weight(apex + x);
        M += w;
        S1 += w * x;
      }
    });
    c = M > 0.0 ? Vec3(o + S1 / M) : o;
  }

  bool clip(const Vec3 &n, double d, std::int64_t ftag, double eps)
  {
    const int nv = v.size();
    dist.resize(nv);
    side.resize(nv);
    bool any_out = false, any_in = false;
    for (int i = 0; i < nv; i++) {
      dist[i] = n.dot(v[i]) - d;
      if (dist[i] > eps) any_out = true;
      if (dist[i] < -eps) any_in = true;
    }
    if (!any_out) return false;
    if (!any_in) {
      v.clear();
      idx.clear();
      beg.assign(1, 0);
      tag.clear();
      return true;
    }
    for (int i = 0; i < nv; i++) side[i] = dist[i] > eps ? 1 : (dist[i] < -eps ? -1 : 0);

    v2.clear();
    remap.assign(nv, -1);
    onplane.clear();
    for (int i = 0; i < nv; i++)
      if (side[i] <= 0) {
        remap[i] = v2.size();
        v2.push_back(v[i]);
        if (side[i] == 0) onplane.push_back(remap[i]);
      }
    cuts.clear();
    auto cut_vertex = [&](int a, int b) {
      const int lo = std::min(a, b), hi = std::max(a, b);
      for (const Cut &c : cuts)
        if (c.a == lo && c.b == hi) return c.id;
      const int in = side[a] < 0 ? a : b, out = side[a] < 0 ? b : a;
      const double lam = dist[in] / (dist[in] - dist[out]);
      v2.push_back(v[in] + lam * (v[out] - v[in]));
      const int id = v2.size() - 1;
      cuts.push_back({lo, hi, id});
      onplane.push_back(id);
      return id;
    };

    idx2.clear();
    beg2.assign(1, 0);
    tag2.clear();
    for (int f = 0; f < nfaces(); f++) {
      const int b = beg[f], m = beg[f + 1] - b;
      const std::size_t start = idx2.size();
      for (int k = 0; k < m; k++) {
        const int a = idx[b + k], c = idx[b + (k + 1) % m];
        if (side[a] <= 0) idx2.push_back(remap[a]);
        if ((side[a] < 0 && side[c] > 0) || (side[a] > 0 && side[c] < 0))
          idx2.push_back(cut_vertex(a, c));
      }
      if (idx2.size() - start >= 3) {
        beg2.push_back(idx2.size());
        tag2.push_back(tag[f]);
      } else
        idx2.resize(start);
    }

    std::sort(onplane.begin(), onplane.end());
    onplane.erase(std::unique(onplane.begin(), onplane.end()), onplane.end());
    if (onplane.size() >= 3) {
      Vec3 c = Vec3::Zero();
      for (int i : onplane) c += v2[i];
      c /= onplane.size();
      const Vec3 u = (std::abs(n[0]) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0)).cross(n).normalized();
      const Vec3 w = n.cross(u);
      ang.clear();
      for (int i : onplane) {
        const Vec3 r = v2[i] - c;
        ang.emplace_back(std::atan2(r.dot(w), r.dot(u)), i);
      }
      std::sort(ang.begin(), ang.end());
      for (auto &a : ang) idx2.push_back(a.second);
      beg2.push_back(idx2.size());
      tag2.push_back(ftag);
    }

    // compact: vertices renumbered in order of first use (as remove_small_faces(0))
    used.assign(v2.size(), -1);
    v.clear();
    for (int &i : idx2) {
      if (used[i] < 0) {
        used[i] = v.size();
        v.push_back(v2[i]);
      }
      i = used[i];
    }
    std::swap(idx, idx2);
    std::swap(beg, beg2);
    std::swap(tag, tag2);
    return true;
  }

 private:
  struct Cut {
    int a, b, id;
  };
  std::vector<Vec3> v2;
  std::vector<int> idx2, beg2;
  std::vector<std::int64_t> tag2;
  std::vector<double> dist;
  std::vector<signed char> side;
  std::vector<int> remap, onplane, used;
  std::vector<Cut> cuts;
  std::vector<std::pair<double, int>> ang;
};

/* ---------------------------------------------------------------------- */
// Delaunay neighbours (CSR)

struct Neighbours {
  std::vector<int> beg, nbr;
};

Neighbours delaunay_neighbours(const std::vector<Vec3> &seeds)
{
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb>;
  using DT = CGAL::Delaunay_triangulation_3<K, Tds>;

  const int n = seeds.size();
  std::vector<std::pair<K::Point_3, int>> pts;
  pts.reserve(n);
  for (int i = 0; i < n; i++) pts.emplace_back(K::Point_3(seeds[i][0], seeds[i][1], seeds[i][2]), i);
  DT dt(pts.begin(), pts.end());
  if ((int) dt.number_of_vertices() != n)
    throw std::runtime_error("ldem-voronoi: " + std::to_string(n - (int) dt.number_of_vertices()) +
                             " coincident seed(s); cannot tessellate");
  if (dt.dimension() < 3) {
    // coplanar seeds (one layer of grains, two or three grains) or collinear ones: the
    // cells are prisms through the specimen, and the edges of the 2D (1D) Delaunay
    // triangulation are the candidate neighbours
    std::vector<std::vector<int>> adj(n);
    for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
      const int a = e->first->vertex(e->second)->info();
      const int b = e->first->vertex(e->third)->info();
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
    Neighbours nb;
    nb.beg.assign(n + 1, 0);
    for (int i = 0; i < n; i++) {
      nb.nbr.insert(nb.nbr.end(), adj[i].begin(), adj[i].end());
      nb.beg[i + 1] = nb.nbr.size();
    }
    return nb;
  }

  // neighbours from the finite cells (iterating the finite cells is much
  // cheaper than CGAL's finite-edge iterator; every finite edge belongs to a
  // finite cell): cells incident to each vertex, then their vertices, deduplicated
  std::vector<std::array<int, 4>> tets;
  tets.reserve(dt.number_of_finite_cells());
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c)
    tets.push_back({c->vertex(0)->info(), c->vertex(1)->info(), c->vertex(2)->info(),
                    c->vertex(3)->info()});
  std::vector<int> cbeg(n + 1, 0);
  for (const auto &t : tets)
    for (int k = 0; k < 4; k++) cbeg[t[k] + 1]++;
  for (int i = 0; i < n; i++) cbeg[i + 1] += cbeg[i];
  std::vector<int> inc(cbeg[n]);
  {
    std::vector<int> fill(cbeg.begin(), cbeg.end() - 1);
    for (int c = 0; c < (int) tets.size(); c++)
      for (int k = 0; k < 4; k++) inc[fill[tets[c][k]]++] = c;
  }
  Neighbours nb;
  nb.beg.assign(n + 1, 0);
  nb.nbr.reserve(16 * (std::size_t) n);
  std::vector<int> stamp(n, -1);
  for (int i = 0; i < n; i++) {
    stamp[i] = i;
    for (int m = cbeg[i]; m < cbeg[i + 1]; m++)
      for (int k = 0; k < 4; k++) {
        const int j = tets[inc[m]][k];
        if (stamp[j] != i) {
          stamp[j] = i;
          nb.nbr.push_back(j);
        }
      }
    nb.beg[i + 1] = nb.nbr.size();
  }
  return nb;
}

/* ---------------------------------------------------------------------- */
// all cells of one tessellation; visit(i, cell) is called for each

/* The seeds and their periodic images within `margin` of the box along the
   periodic directions (all of them for margin >= L): the first n are the
   seeds; orig[k] is the seed that point k is an image of. */
void periodic_images(const Domain &dom, const std::vector<Vec3> &seeds, const Vec3 &margin,
                     std::vector<Vec3> &pts, std::vector<int> &orig)
{
  const int n = seeds.size();
  pts = seeds;
  orig.resize(n);
  for (int i = 0; i < n; i++) orig[i] = i;
  const Vec3 h = 0.5 * dom.L;
  int lim[3];
  for (int d = 0; d < 3; d++) lim[d] = dom.periodic[d] ? 1 : 0;
  for (int sx = -lim[0]; sx <= lim[0]; sx++)
    for (int sy = -lim[1]; sy <= lim[1]; sy++)
      for (int sz = -lim[2]; sz <= lim[2]; sz++) {
        if (!sx && !sy && !sz) continue;
        const Vec3 shift(sx * dom.L[0], sy * dom.L[1], sz * dom.L[2]);
        for (int i = 0; i < n; i++) {
          const Vec3 p = seeds[i] + shift;
          bool keep = true;
          for (int d = 0; d < 3 && keep; d++)
            if (dom.periodic[d]) keep = p[d] >= -h[d] - margin[d] && p[d] <= h[d] + margin[d];
          if (keep) {
            pts.push_back(p);
            orig.push_back(i);
          }
        }
      }
}

/* One pass of build_cells with the periodic images within `margin`; returns
   false when a cell may miss a neighbour beyond the margin (the empty sphere of
   one of its vertices reaches beyond the region the images cover). */
bool build_cells_once(const Domain &dom, const std::vector<Vec3> &seeds_in, const Vec3 &margin,
                      int threads, const std::function<void(int, const FastCell &)> &visit,
                      TessellationStats *stats)
{
  const int n = seeds_in.size();
  const bool per = dom.kind == Domain::BOX && dom.any_periodic();
  std::vector<Vec3> ext;
  std::vector<int> orig;
  if (per) periodic_images(dom, seeds_in, margin, ext, orig);
  const std::vector<Vec3> &seeds = per ? ext : seeds_in;
  auto t0 = Clock::now();
  const Neighbours nb = delaunay_neighbours(seeds);
  if (stats) stats->t_delaunay += seconds_since(t0);
  t0 = Clock::now();

  const double eps = 1e-12 * dom.size();
  // start polyhedron: the box itself (enlarged by the margin along periodic
  // directions), or for the cylinder a box around the prism whose side planes
  // are applied after the bisectors (only those that can reach the cell);
  // tags -1..-4 of that box never survive.
  ConvexPolyhedron start;
  std::vector<Domain::Plane> sides;
  if (dom.kind == Domain::BOX)
    start = ConvexPolyhedron::box(-0.5 * dom.L - margin, 0.5 * dom.L + margin);
  else {
    const double b = 1.01 * dom.circumradius();
    start = ConvexPolyhedron::box(Vec3(-b, -b, -0.5 * dom.H), Vec3(b, b, 0.5 * dom.H));
    for (const auto &p : dom.planes())
      if (p.tag == -10) sides.push_back(p);
  }

  const int nt = nthreads(threads);
  std::vector<FastCell> cell(nt);
  std::vector<std::vector<std::pair<double, int>>> order(nt);
  std::atomic<int> inexact(0);
  parallel_for(n, nt, [&](int b, int e, int tid) {
    FastCell &c = cell[tid];
    auto &ord = order[tid];
    for (int i = b; i < e; i++) {
      const Vec3 &xi = seeds[i];
      c.set(start);
      ord.clear();
      for (int k = nb.beg[i]; k < nb.beg[i + 1]; k++) {
        const int j = nb.nbr[k];
        ord.emplace_back((seeds[j] - xi).squaredNorm(), j);
      }
      std::sort(ord.begin(), ord.end());
      double rmax = c.max_dist(xi);
      for (const auto &o : ord) {
        const double r = std::sqrt(o.first);
        if (0.5 * r >= rmax) break;    // this and all farther bisectors miss the cell
        const Vec3 &xj = seeds[o.second];
        const Vec3 nrm = (xj - xi) / r;
        const double d = nrm.dot(xi + xj) / 2.0;
        if (c.clip(nrm, d, (per ? orig[o.second] : o.second) + 1, eps)) {
          if (c.v.empty()) break;
          rmax = c.max_dist(xi);
        }
      }
      for (const auto &p : sides) {
        if (c.v.empty()) break;
        if (p.d - p.n.dot(xi) >= rmax) continue;
        if (c.clip(p.n, p.d, p.tag, eps)) rmax = c.max_dist(xi);
      }
      if (c.v.empty())
        throw std::runtime_error("ldem-voronoi: empty cell for seed " + std::to_string(i + 1) +
                                 " (seed outside the domain?)");
      if (per && !inexact.load(std::memory_order_relaxed))
        for (int k : c.idx) {
          const Vec3 &v = c.v[k];
          const double r = (v - xi).norm();
          for (int d = 0; d < 3; d++)
            if (dom.periodic[d] &&
                (v[d] - r < -0.5 * dom.L[d] - margin[d] || v[d] + r > 0.5 * dom.L[d] + margin[d]))
              inexact = 1;
        }
      visit(i, c);
    }
  });
  if (stats) stats->t_cells += seconds_since(t0);
  return !inexact;
}

/* All cells.  A periodic box: the cells of the seeds among the seeds and their
   images within a margin of the box (3 mean spacings, doubled up to one period
   until every cell is exact). */
void build_cells(const Domain &dom, const std::vector<Vec3> &seeds, int threads,
                 const std::function<void(int, const FastCell &)> &visit, TessellationStats *stats)
{
  Vec3 margin = Vec3::Zero();
  if (dom.kind == Domain::BOX && dom.any_periodic()) {
    const double spacing = std::cbrt(dom.polyhedron_volume() / seeds.size());
    for (int d = 0; d < 3; d++)
      if (dom.periodic[d]) margin[d] = std::min(dom.L[d], 3.0 * spacing);
  }
  while (!build_cells_once(dom, seeds, margin, threads, visit, stats)) {
    bool grown = false;
    for (int d = 0; d < 3; d++)
      if (dom.periodic[d] && margin[d] < dom.L[d]) {
        margin[d] = std::min(dom.L[d], 2.0 * margin[d]);
        grown = true;
      }
    if (!grown)
      throw std::runtime_error("ldem-voronoi: the periodic box is too small for its grains (a "
                               "cell reaches beyond one period of its seed); use more grains");
  }
}

}    // namespace

/* ====================================================================== */

Domain Domain::box(double lx, double ly, double lz)
{
  Domain d;
  d.kind = BOX;
  d.L = Vec3(lx, ly, lz);
  return d;
}

Domain Domain::cylinder(double dd, double h, int sides, bool inscribed)
{
  Domain d;
  d.kind = CYLINDER;
  d.D = dd;
  d.H = h;
  d.sides = sides;
  d.inscribed = inscribed;
  return d;
}

Vec3 Domain::wrap(const Vec3 &x) const
{
  Vec3 y = x;
  for (int d = 0; d < 3; d++)
    if (periodic[d]) {
      y[d] -= L[d] * std::floor((x[d] + 0.5 * L[d]) / L[d]);
      if (y[d] >= 0.5 * L[d]) y[d] -= L[d];    // round-off of the floor
    }
  return y;
}

Vec3 Domain::minimum_image(const Vec3 &dx) const
{
  Vec3 y = dx;
  for (int d = 0; d < 3; d++)
    if (periodic[d]) y[d] -= L[d] * std::round(dx[d] / L[d]);
  return y;
}

double Domain::circumradius() const
{
  const double R = 0.5 * D;
  if (inscribed) return R;
  const int M = sides;
  return R * std::sqrt(2.0 * M_PI / (M * std::sin(2.0 * M_PI / M)));
}

double Domain::apothem() const { return circumradius() * std::cos(M_PI / sides); }

double Domain::exact_volume() const
{
  if (kind == BOX) return L[0] * L[1] * L[2];
  return M_PI * 0.25 * D * D * H;
}

double Domain::polyhedron_volume() const
{
  if (kind == BOX) return L[0] * L[1] * L[2];
  const double rc = circumradius();
  return 0.5 * sides * rc * rc * std::sin(2.0 * M_PI / sides) * H;
}

double Domain::size() const
{
  if (kind == BOX) return L.maxCoeff();
  return std::max(D, H);
}

Vec3 Domain::bbox_lo() const { return -bbox_hi(); }

Vec3 Domain::bbox_hi() const
{
  if (kind == BOX) return 0.5 * L;
  // the nominal cylinder, enlarged to the prism's vertices where they stick out
  const double R = 0.5 * D, rc = circumradius(), dphi = 2.0 * M_PI / sides;
  double xm = R, ym = R;
  for (int k = 0; k < sides; k++) {
    xm = std::max(xm, std::abs(rc * std::cos((k + 0.5) * dphi)));
    ym = std::max(ym, std::abs(rc * std::sin((k + 0.5) * dphi)));
  }
  return Vec3(xm, ym, 0.5 * H);
}

ConvexPolyhedron Domain::polyhedron() const
{
  if (kind == BOX) return ConvexPolyhedron::box(-0.5 * L, 0.5 * L);
  return ConvexPolyhedron::prism(0.0, 0.0, circumradius(), -0.5 * H, 0.5 * H, sides);
}

std::vector<Domain::Plane> Domain::planes() const
{
  std::vector<Plane> p;
  if (kind == BOX) {
    for (int a = 0; a < 3; a++) {
      Vec3 e = Vec3::Zero();
      e[a] = 1.0;
      p.push_back({-e, 0.5 * L[a], -(2 * a + 1)});
      p.push_back({e, 0.5 * L[a], -(2 * a + 2)});
    }
    return p;
  }
  // face k of ConvexPolyhedron::prism joins the vertices at (k+1/2) and (k+3/2) dphi
  const double dphi = 2.0 * M_PI / sides, a = apothem();
  for (int k = 0; k < sides; k++) {
    const double phi = (k + 1) * dphi;
    p.push_back({Vec3(std::cos(phi), std::sin(phi), 0.0), a, -10});
  }
  p.push_back({Vec3(0, 0, -1), 0.5 * H, -5});
  p.push_back({Vec3(0, 0, 1), 0.5 * H, -6});
  return p;
}

bool Domain::inside(const Vec3 &x) const
{
  for (const Plane &p : planes())
    if (p.n.dot(x) >= p.d) return false;
  return true;
}

/* ---------------------------------------------------------------------- */

std::vector<Vec3> LDEM::Voronoi::random_seeds(const Domain &dom, int n, std::uint64_t seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Vec3 lo = dom.bbox_lo(), hi = dom.bbox_hi();
  const std::vector<Domain::Plane> planes = dom.planes();
  // keep seeds a little away from the surface (1e-9 of the size), so that no
  // cell degenerates
  const double margin = 1e-9 * dom.size();
  std::vector<Vec3> s;
  s.reserve(n);
  // the specimen fills at least pi/4 of its bounding box: a few draws per seed, unless
  // the specimen has no room for seeds inside its margin (bounded instead of looping)
  const double max_draws = 1000.0 * n + 1e6;
  double draws = 0.0;
  while ((int) s.size() < n) {
    if (++draws > max_draws)
      throw std::runtime_error("gave up drawing seeds after " + std::to_string((long long) max_draws) +
                               " random points: is the specimen thinner than its margin?");
    Vec3 x;
    for (int k = 0; k < 3; k++) x[k] = lo[k] + (hi[k] - lo[k]) * U(rng);
    bool ok = true;
    for (const auto &p : planes)
      if (p.n.dot(x) > p.d - margin) {
        ok = false;
        break;
      }
    if (ok) s.push_back(x);
  }
  return s;
}

/* ---------------------------------------------------------------------- */
// graded grain size

double Grading::lloyd_weight(const Vec3 &x) const
{
  const double q = s0 / size(x);
  if (lloyd_exponent == 5.0) return q * q * q * q * q;
  if (lloyd_exponent == 3.0) return q * q * q;
  return std::pow(q, lloyd_exponent);
}

void LDEM::Voronoi::check_grading(const Domain &dom, const Grading &g)
{
  if (!(g.r0 > 0.0) || !std::isfinite(g.r0)) throw std::runtime_error("--grade: R0 must be positive");
  if (!(g.ratio >= 1.0) || !std::isfinite(g.ratio))
    throw std::runtime_error("--grade: RATIO must be at least 1 (the coarsest over the finest grain size)");
  if (!(g.growth > 1.0) || !std::isfinite(g.growth))
    throw std::runtime_error("--grade: GROWTH must be greater than 1 (the size ratio of neighbouring grains)");
  for (int k = 0; k < 3; k++)
    if (!std::isfinite(g.p[k])) throw std::runtime_error("--grade: the point must be finite");
  // inside or on the surface, to 1e-9 of the specimen size; for a cylinder on
  // the true cylinder is accepted too (its prism's faces lie up to
  // R (1 - cos(pi/M)) inside the circle)
  const double tol = 1e-9 * dom.size();
  bool ok = true;
  for (const auto &pl : dom.planes())
    if (pl.n.dot(g.p) > pl.d + tol) ok = false;
  if (!ok && dom.kind == Domain::CYLINDER) {
    const double R = 0.5 * dom.D;
    ok = std::abs(g.p[2]) <= 0.5 * dom.H + tol && g.p.head<2>().norm() <= R + tol;
  }
  if (!ok) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "--grade: the point (%.6g, %.6g, %.6g) lies outside the specimen; give a point "
                  "inside it or on its surface (the specimen is centred at the origin)",
                  g.p[0], g.p[1], g.p[2]);
    throw std::runtime_error(buf);
  }
}

namespace {

/* The specimen seen from the point p: a convex polyhedron is star-shaped about
   any point inside or on it, so it is {p + r u : 0 <= r < t(u)} with t(u) the
   distance to its surface along the unit vector u.  Then
       integral f(|x - p|) dV = integral over the sphere of F(t(u)) du,
   F(t) = integral_0^t f(r) r^2 dr,
   here with F in closed form and the directions u a spherical Fibonacci
   lattice of equal weights 4 pi / K.  The weights are rescaled so that the
   same rule integrates f = 1 to the polyhedron's exact volume. */
struct RadialQuadrature {
  std::vector<double> t;
  double w = 0.0;

  RadialQuadrature(const Domain &dom, const Vec3 &p)
  {
    const int K = 1 << 17;
    const std::vector<Domain::Plane> planes = dom.planes();
    t.resize(K);
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    double V = 0.0;
    for (int k = 0; k < K; k++) {
      const double z = 1.0 - (2.0 * k + 1.0) / K, rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      const Vec3 u(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
      double tk = HUGE_VAL;
      for (const auto &pl : planes) {
        const double nu = pl.n.dot(u);
        // p on (or, on a cylinder's circle, just outside) a plane: no room that way
        if (nu > 0.0) tk = std::min(tk, std::max(0.0, pl.d - pl.n.dot(p)) / nu);
      }
      t[k] = tk;
      V += tk * tk * tk / 3.0;
    }
    w = V > 0.0 ? dom.polyhedron_volume() / V : 0.0;
  }
};

// F(t) = integral_0^t r^2 / s(r)^3 dr for the size law of g
double graded_F(const Grading &g, double t)
{
  const double s0 = g.s0, r0 = g.r0, k = g.growth - 1.0, rc = g.r_cap();
  if (t <= r0) return t * t * t / (3.0 * s0 * s0 * s0);
  double F = r0 * r0 * r0 / (3.0 * s0 * s0 * s0);
  // s = s0 + k (r - r0) = u, r = (u - a)/k with a = s0 - k r0:
  // integral r^2/u^3 dr = (1/k^3) [ln u + 2a/u - a^2/(2 u^2)]
  const double a = s0 - k * r0;
  auto G = [&](double r) {
    const double u = s0 + k * (r - r0);
    return (std::log(u) + 2.0 * a / u - a * a / (2.0 * u * u)) / (k * k * k);
  };
  const double te = std::min(t, rc);
  F += G(te) - G(r0);
  if (t > rc) {
    const double sm = g.ratio * s0;
    F += (t * t * t - rc * rc * rc) / (3.0 * sm * sm * sm);
  }
  return F;
}

double graded_count(const RadialQuadrature &q, const Grading &g)
{
  double N = 0.0;
  for (double t : q.t) N += graded_F(g, t);
  return N * q.w;
}

}    // namespace

double LDEM::Voronoi::graded_count(const Domain &dom, const Grading &g)
{
  if (!g.active()) throw std::runtime_error("graded_count: s0 must be positive");
  return ::graded_count(RadialQuadrature(dom, g.p), g);
}

double LDEM::Voronoi::graded_s0(const Domain &dom, const Grading &g, double n)
{
  // the count falls monotonically with s0, from V/s0^3 (all fine) to at
  // least V/(ratio s0)^3 (all coarse): s0 lies in [(V/n)^(1/3)/ratio, (V/n)^(1/3)]
  const RadialQuadrature q(dom, g.p);
  Grading h = g;
  const double s_uni = std::cbrt(dom.polyhedron_volume() / n);
  double lo = std::log(s_uni / g.ratio), hi = std::log(s_uni);
  for (int it = 0; it < 200 && hi - lo > 1e-13; it++) {
    const double mid = 0.5 * (lo + hi);
    h.s0 = std::exp(mid);
    if (::graded_count(q, h) > n)
      lo = mid;
    else
      hi = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

std::vector<Vec3> LDEM::Voronoi::graded_seeds(const Domain &dom, const Grading &g, int n,
                                              std::uint64_t seed)
{
  check_grading(dom, g);
  if (!g.active()) throw std::runtime_error("--grade: s0 must be positive");
  const Vec3 lo = dom.bbox_lo(), hi = dom.bbox_hi();
  // a point of the bounding box is kept with probability (s0/s)^3, so about
  // n Vbox / integral (s0/s)^3 dV points are drawn: refuse what would take
  // minutes, and bound the loop so that it cannot run on forever
  const double vbox = (hi - lo).prod();
  const double veff = graded_count(dom, g) * g.s0 * g.s0 * g.s0;
  const double expect = n * vbox / veff;
  if (expect > 2e9) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "--grade: %d seeds at the acceptance rate %.3g of this size field would need about "
                  "%.3g random points (limit 2e9); use a smaller RATIO, a larger R0 or fewer grains",
                  n, veff / vbox, expect);
    throw std::runtime_error(buf);
  }
  const double max_draws = std::max(1e6, 20.0 * expect);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const std::vector<Domain::Plane> planes = dom.planes();
  const double margin = 1e-9 * dom.size();    // as random_seeds
  std::vector<Vec3> s;
  s.reserve(n);
  double draws = 0.0;
  while ((int) s.size() < n) {
    if (++draws > max_draws)
      throw std::runtime_error("--grade: gave up drawing seeds after " + std::to_string((long long) max_draws) +
                               " random points (" + std::to_string(s.size()) + " of " +
                               std::to_string(n) + " placed)");
    Vec3 x;
    for (int k = 0; k < 3; k++) x[k] = lo[k] + (hi[k] - lo[k]) * U(rng);
    bool ok = true;
    for (const auto &p : planes)
      if (p.n.dot(x) > p.d - margin) {
        ok = false;
        break;
      }
    if (!ok) continue;
    const double q = g.s0 / g.size(x);
    if (U(rng) < q * q * q) s.push_back(x);
  }
  return s;
}

Vec3 LDEM::Voronoi::weighted_centroid(const ConvexPolyhedron &c, const Grading &g, double *mass)
{
  FastCell fc;
  fc.set(c);
  double M;
  Vec3 x;
  fc.weighted_centroid(g, M, x);
  if (mass) *mass = M;
  return x;
}

std::vector<Vec3> LDEM::Voronoi::lattice_seeds(const Domain &dom, int nx, int ny, int nz)
{
  if (dom.kind != Domain::BOX) throw std::runtime_error("ldem-voronoi: --lattice needs --box");
  std::vector<Vec3> s;
  s.reserve((std::size_t) nx * ny * nz);
  const Vec3 lo = dom.bbox_lo();
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++)
        s.emplace_back(lo[0] + (i + 0.5) * dom.L[0] / nx, lo[1] + (j + 0.5) * dom.L[1] / ny,
                       lo[2] + (k + 0.5) * dom.L[2] / nz);
  return s;
}

/* ---------------------------------------------------------------------- */

void LDEM::Voronoi::cell_centroids(const Domain &dom, const std::vector<Vec3> &seeds, int threads,
                                   std::vector<Vec3> &centroid, std::vector<double> &volume,
                                   TessellationStats *stats, const Grading *grading)
{
  centroid.assign(seeds.size(), Vec3::Zero());
  volume.assign(seeds.size(), 0.0);
  if (grading && grading->active()) {
    build_cells(
        dom, seeds, threads,
        [&](int i, const FastCell &c) {
          double M;
          Vec3 x;
          c.volume_centroid(volume[i], x);
          c.weighted_centroid(*grading, M, centroid[i]);
        },
        stats);
    return;
  }
  build_cells(
      dom, seeds, threads,
      [&](int i, const FastCell &c) { c.volume_centroid(volume[i], centroid[i]); }, stats);
}

Tessellation LDEM::Voronoi::tessellate(const Domain &dom, std::vector<Vec3> seeds,
                                       const TessellateOptions &opt)
{
  const int n = seeds.size();
  if (n < 2) throw std::runtime_error("ldem-voronoi: need at least 2 grains");
  Tessellation T;
  T.domain = dom;
  for (const Vec3 &x : seeds)
    if (!dom.inside(x)) throw std::runtime_error("ldem-voronoi: a seed lies outside the domain");
  for (int i : opt.pinned)
    if (i < 0 || i >= n) throw std::runtime_error("ldem-voronoi: a pinned seed index is out of range");

  // Lloyd iterations
  auto t0 = Clock::now();
  std::vector<Vec3> cen;
  std::vector<double> vol;
  for (int it = 0; it < opt.lloyd; it++) {
    cell_centroids(dom, seeds, opt.threads, cen, vol, &T.stats, &opt.grading);
    for (int i : opt.pinned) cen[i] = seeds[i];
    seeds = cen;
    if (dom.any_periodic())
      for (Vec3 &x : seeds) x = dom.wrap(x);
    T.stats.lloyd_iterations++;
  }
  T.stats.t_lloyd = seconds_since(t0);

  // final tessellation
  t0 = Clock::now();
  T.cells.assign(n, ConvexPolyhedron());
  build_cells(dom, seeds, opt.threads, [&](int i, const FastCell &c) { c.get(T.cells[i]); },
              &T.stats);
  T.seeds = seeds;

  // remove tiny faces (a face below min_area changes sum(A n) of its cell by
  // less than min_area, i.e. by ~2e-15 of a mean cell's surface)
  const double vmean = dom.polyhedron_volume() / n;
  const double min_area = 1e-14 * std::cbrt(vmean * vmean);
  T.stats.min_area = min_area;
  const int nt = nthreads(opt.threads);
  std::vector<int> nsmall(nt, 0);
  std::vector<double> amax(nt, 0.0);
  parallel_for(n, nt, [&](int b, int e, int tid) {
    for (int i = b; i < e; i++) {
      ConvexPolyhedron &c = T.cells[i];
      int small = 0;
      for (int f = 0; f < (int) c.faces.size(); f++) {
        const double a = c.facet(f).area;
        if (a < min_area) {
          small++;
          amax[tid] = std::max(amax[tid], a);
        }
      }
      if (small) {
        c.remove_small_faces(min_area);
        nsmall[tid] += small;
      }
    }
  });

  // periodic box: a cell whose centroid (the grain's position) lies outside the
  // box moves, with its nucleus, by one period, so that every grain sits in the box
  if (dom.any_periodic())
    parallel_for(n, nt, [&](int b, int e, int) {
      for (int i = b; i < e; i++) {
        ConvexPolyhedron &c = T.cells[i];
        const Vec3 x = c.mass_properties().centroid;
        const Vec3 shift = dom.wrap(x) - x;
        if (shift.squaredNorm() == 0.0) continue;
        for (Vec3 &v : c.verts) v += shift;
        T.seeds[i] += shift;
      }
    });

  // facet consistency: face (i, tag j) <=> face (j, tag i)
  std::vector<std::vector<std::int64_t>> tags(n);
  for (int i = 0; i < n; i++) {
    for (const auto &f : T.cells[i].faces)
      if (f.tag > 0) tags[i].push_back(f.tag);
    std::sort(tags[i].begin(), tags[i].end());
    // a periodic box under three grains across: a grain meets another twice
    if (std::adjacent_find(tags[i].begin(), tags[i].end()) != tags[i].end())
      throw std::runtime_error("ldem-voronoi: grain " + std::to_string(i + 1) +
                               " shares two facets with one neighbour (the periodic box is "
                               "too small across: fewer than about 3 grains per period)");
  }
  std::vector<int> ndrop(nt, 0);
  parallel_for(n, nt, [&](int b, int e, int tid) {
    for (int i = b; i < e; i++) {
      ConvexPolyhedron &c = T.cells[i];
      std::vector<ConvexPolyhedron::Face> keep;
      bool drop = false;
      for (int f = 0; f < (int) c.faces.size(); f++) {
        const std::int64_t j = c.faces[f].tag;
        bool ok = true;
        if (j > 0) {
          const auto &tj = tags[j - 1];
          ok = j != i + 1 && std::binary_search(tj.begin(), tj.end(), (std::int64_t) i + 1);
        }
        if (ok)
          keep.push_back(c.faces[f]);
        else {
          drop = true;
          ndrop[tid]++;
          amax[tid] = std::max(amax[tid], c.facet(f).area);
        }
      }
      if (drop) {
        c.faces = std::move(keep);
        c.remove_small_faces(0.0);    // compacts the vertices
      }
    }
  });
  for (int t = 0; t < nt; t++) {
    T.stats.removed_small += nsmall[t];
    T.stats.dropped_unmatched += ndrop[t];
    T.stats.dropped_max_area = std::max(T.stats.dropped_max_area, amax[t]);
  }
  T.stats.t_final = seconds_since(t0);
  return T;
}
