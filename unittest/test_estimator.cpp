// Weights of the symmetric strain estimator (src/LDEM/ldem_estimator.*): exact for affine
// fields on every grain, and the shared facet interpolation makes uniform stress an
// equilibrium state of every interior grain (sum_k g_jk - g_kj = 0).
#include "ldem_estimator.h"
#include "ldem_voronoi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

using namespace LDEM;
using namespace LDEM::Voronoi;

namespace {

struct Cells {
  std::vector<ConvexPolyhedron> poly;
  std::vector<std::vector<double>> h;
  std::vector<Vec3> nuclei;
};

// nucleus distances as the pre-processor writes them: across an interior face the
// distance between the nuclei, on a surface face twice the nucleus-plane distance
Cells cells_of(const Tessellation &T)
{
  Cells c;
  c.poly = T.cells;
  c.nuclei = T.seeds;
  for (std::size_t i = 0; i < T.cells.size(); i++) {
    std::vector<double> h;
    for (int f = 0; f < (int) T.cells[i].faces.size(); f++) {
      const auto tag = T.cells[i].faces[f].tag;
      if (tag > 0)
        h.push_back((T.seeds[tag - 1] - T.seeds[i]).norm());
      else {
        const FacetProperties fp = T.cells[i].facet(f);
        h.push_back(2.0 * fp.normal.dot(fp.centroid - T.seeds[i]));
      }
    }
    c.h.push_back(h);
  }
  return c;
}

const Cells &box_cells()
{
  static const Cells c = [] {
    const Domain d = Domain::box(0.05, 0.05, 0.05);
    TessellateOptions o;
    o.lloyd = 5;
    return cells_of(tessellate(d, random_seeds(d, 1000, 11), o));
  }();
  return c;
}

}    // namespace

TEST(Estimator, ExactForAffineFieldsOnEveryGrain)
{
  const Cells &c = box_cells();
  double worst = 0.0;
  int shared = 0, one_sided = 0;
  for (std::size_t i = 0; i < c.poly.size(); i++) {
    const EstimatorWeights W = estimator_weights(c.poly[i], c.h[i]);
    ASSERT_TRUE(W.ok) << "grain " << i + 1;
    worst = std::max(worst, W.residual);
    shared += W.shared;
    one_sided += W.one_sided;
    // and directly: a random affine displacement field gives back its gradient
    const Mat3 G = (Mat3() << 1, -2, 3, 0.5, 2, -1, 0.3, 0.7, -0.4).finished();
    Mat3 S = Mat3::Zero();
    for (int f = 0; f < (int) c.poly[i].faces.size(); f++) {
      const auto tag = c.poly[i].faces[f].tag;
      if (tag <= 0) continue;
      const Vec3 d = c.nuclei[tag - 1] - c.nuclei[i];
      S += (G * d) * W.g[f].transpose();
    }
    EXPECT_LT((S / W.volume - G).cwiseAbs().maxCoeff(), 1e-9 * G.cwiseAbs().maxCoeff());
  }
  std::printf("facets: %d shared, %d one-sided; worst residual %.2e\n", shared, one_sided, worst);
  EXPECT_LT(worst, 1e-10);
  // almost every interior facet side takes the shared form
  EXPECT_LT(one_sided, 0.02 * shared);
}

TEST(Estimator, UniformStressIsAnEquilibriumOfInteriorGrains)
{
  const Cells &c = box_cells();
  const int n = (int) c.poly.size();
  std::vector<std::map<long, Vec3>> g(n);    // g[i][j]: grain i's vector for neighbour j
  std::vector<bool> surface(n, false);       // a surface face or a one-sided facet
  for (int i = 0; i < n; i++) {
    const EstimatorWeights W = estimator_weights(c.poly[i], c.h[i]);
    for (int f = 0; f < (int) c.poly[i].faces.size(); f++) {
      const auto tag = c.poly[i].faces[f].tag;
      if (tag > 0) g[i][tag - 1] = W.g[f];
      else surface[i] = true;
    }
    if (W.one_sided) surface[i] = true;
  }
  double worst = 0.0, scale = 0.0;
  int checked = 0;
  for (int j = 0; j < n; j++) {
    // interior: neither the grain nor a neighbour uses a one-sided interpolation
    bool interior = !surface[j];
    for (const auto &kv : g[j]) interior = interior && !surface[kv.first];
    if (!interior) continue;
    Vec3 r = Vec3::Zero();
    for (const auto &kv : g[j]) {
      ASSERT_TRUE(g[kv.first].count(j)) << "facet " << j + 1 << "-" << kv.first + 1;
      r += kv.second - g[kv.first].at(j);
      scale = std::max(scale, kv.second.norm());
    }
    worst = std::max(worst, r.norm());
    checked++;
  }
  std::printf("interior grains %d, worst |sum_k g_jk - g_kj| / max |g| = %.2e\n", checked,
              worst / scale);
  EXPECT_GT(checked, 200);
  EXPECT_LT(worst, 1e-10 * scale);
}

TEST(Estimator, AreaVectorsWhereTheFacetCentroidIsOnTheNucleiSegment)
{
  // the middle cube of a 3 x 3 x 3 cubic lattice: every facet centroid lies on the nuclei
  // segment, so the interpolation is the midpoint and g = A n / 2 (four cells share each
  // edge here: the ring differs between the two sides, and must not matter)
  ConvexPolyhedron cube = ConvexPolyhedron::box(Vec3(-0.5, -0.5, -0.5), Vec3(0.5, 0.5, 0.5));
  for (auto &f : cube.faces) f.tag = 100 - f.tag;    // all interior (neighbour IDs 101..106)
  std::vector<double> h(6, 1.0);
  const EstimatorWeights W = estimator_weights(cube, h);
  ASSERT_TRUE(W.ok);
  EXPECT_EQ(W.shared, 6);
  for (int f = 0; f < 6; f++) {
    const FacetProperties fp = cube.facet(f);
    EXPECT_LT((W.g[f] - 0.5 * fp.area * fp.normal).norm(), 1e-15);
  }
}

TEST(Estimator, NoEstimateWithoutThreeDirections)
{
  // a cube bonded across two opposite faces only: no 3D gradient
  ConvexPolyhedron cube = ConvexPolyhedron::box(Vec3(-0.5, -0.5, -0.5), Vec3(0.5, 0.5, 0.5));
  cube.faces[0].tag = 7;
  cube.faces[1].tag = 8;
  std::vector<double> h(6, 1.0);
  EXPECT_FALSE(estimator_weights(cube, h).ok);
}

namespace {

// cracks: some bonds between grains away from the surface broken; per grain the cut faces
// and, with the ring rule, the (facet, ring member) pairs that a broken bond between the
// facet's neighbour and the member removes (as fix fictitious-stress builds them)
struct Cracked {
  std::vector<std::vector<char>> cut;
  std::vector<std::vector<std::pair<int, int>>> drop;
  std::vector<std::set<long>> broken;    // per grain: the IDs of its broken partners
};

Cracked crack(const Cells &c, int nbonds, unsigned seed, bool ring_rule)
{
  const int n = (int) c.poly.size();
  Cracked k;
  k.broken.assign(n, {});
  std::vector<bool> surf(n, false);
  for (int i = 0; i < n; i++)
    for (const auto &f : c.poly[i].faces) surf[i] = surf[i] || f.tag <= 0;
  std::mt19937 rng(seed);
  int made = 0;
  while (made < nbonds) {
    const int i = (int) (rng() % n);
    if (surf[i]) continue;
    const auto &faces = c.poly[i].faces;
    const long m = faces[rng() % faces.size()].tag;
    if (m <= 0 || surf[m - 1] || k.broken[i].count(m)) continue;
    k.broken[i].insert(m);
    k.broken[m - 1].insert(i + 1);
    made++;
  }
  k.cut.assign(n, {});
  k.drop.assign(n, {});
  for (int i = 0; i < n; i++) {
    const auto &faces = c.poly[i].faces;
    for (const auto &f : faces) k.cut[i].push_back(k.broken[i].count(f.tag) ? 1 : 0);
    if (!ring_rule) continue;
    for (int f = 0; f < (int) faces.size(); f++) {
      if (faces[f].tag <= 0) continue;
      const auto &bk = k.broken[faces[f].tag - 1];
      for (int l = 0; l < (int) faces.size(); l++)
        if (l != f && faces[l].tag > 0 && bk.count(faces[l].tag)) k.drop[i].push_back({f, l});
    }
  }
  return k;
}

std::vector<EstimatorWeights> cracked_weights(const Cells &c, const Cracked &k)
{
  std::vector<EstimatorWeights> W;
  for (std::size_t i = 0; i < c.poly.size(); i++) {
    EstimatorInput in;
    in.cut = &k.cut[i];
    in.drop = &k.drop[i];
    in.psi = true;
    W.push_back(estimator_weights(c.poly[i], c.h[i], in));
  }
  return W;
}

// the largest difference between the two sides' interpolations of an intact shared facet
double shared_mismatch(const Cells &c, const std::vector<EstimatorWeights> &W, int *compared)
{
  double worst = 0.0;
  *compared = 0;
  for (int i = 0; i < (int) c.poly.size(); i++)
    for (int f = 0; f < (int) c.poly[i].faces.size(); f++) {
      const long kt = c.poly[i].faces[f].tag;
      if (kt <= 0 || !W[i].two_sided[f]) continue;
      const int k = (int) kt - 1;
      int fk = -1;
      for (int g = 0; g < (int) c.poly[k].faces.size(); g++)
        if (c.poly[k].faces[g].tag == i + 1) fk = g;
      if (fk < 0 || !W[k].two_sided[fk]) continue;
      // i's weights by grain ID (0: i itself) against k's (0: k itself)
      std::map<long, double> a, b;
      for (const auto &p : W[i].psi[f]) a[p.first == 0 ? i + 1 : p.first] += p.second;
      for (const auto &p : W[k].psi[fk]) b[p.first == 0 ? k + 1 : p.first] += p.second;
      for (const auto &p : a) worst = std::max(worst, std::abs(p.second - (b.count(p.first) ? b[p.first] : 0.0)));
      for (const auto &p : b) worst = std::max(worst, std::abs(p.second - (a.count(p.first) ? a[p.first] : 0.0)));
      (*compared)++;
    }
  return worst;
}

}    // namespace

TEST(Estimator, CrackedGrainsStayExactAndShareTheirFacets)
{
  // 12 broken bonds inside the box: a broken facet is a surface face of both grains, and
  // a grain leaves a facet's ring if its bond to either side is broken
  const Cells &c = box_cells();
  const Cracked k = crack(c, 12, 5, true);
  const std::vector<EstimatorWeights> W = cracked_weights(c, k);
  double resid = 0.0;
  for (std::size_t i = 0; i < W.size(); i++) {
    ASSERT_TRUE(W[i].ok) << "grain " << i + 1;
    resid = std::max(resid, W[i].residual);
    for (std::size_t f = 0; f < k.cut[i].size(); f++)
      if (k.cut[i][f]) EXPECT_EQ(W[i].g[f].norm(), 0.0) << "a broken facet keeps a vector";
  }
  EXPECT_LT(resid, 1e-10);    // exact for affine fields on every grain, cracked ones too
  int compared = 0;
  const double mis = shared_mismatch(c, W, &compared);
  std::printf("cracked: %d shared facet sides compared, worst interpolation mismatch %.2e\n",
              compared, mis);
  EXPECT_GT(compared, 10000);
  EXPECT_LT(mis, 1e-12);

  // uniform stress: in equilibrium on every grain whose neighbours and itself use only
  // shared interpolations of intact facets (two layers from a crack or the surface)
  const int n = (int) c.poly.size();
  std::vector<bool> edge(n, false);
  std::vector<std::map<long, Vec3>> g(n);
  for (int i = 0; i < n; i++)
    for (int f = 0; f < (int) c.poly[i].faces.size(); f++) {
      const long tag = c.poly[i].faces[f].tag;
      if (tag > 0) g[i][tag - 1] = W[i].g[f];
      if (!W[i].two_sided[f]) edge[i] = true;    // a surface face, a cut or one-sided facet
    }
  double worst = 0.0, scale = 0.0;
  int checked = 0;
  for (int j = 0; j < n; j++) {
    bool in = !edge[j];
    for (const auto &kv : g[j]) in = in && !edge[kv.first];
    if (!in) continue;
    Vec3 r = Vec3::Zero();
    for (const auto &kv : g[j]) {
      r += kv.second - g[kv.first].at(j);
      scale = std::max(scale, kv.second.norm());
    }
    worst = std::max(worst, r.norm());
    checked++;
  }
  std::printf("cracked: %d grains in equilibrium checked, worst %.2e\n", checked, worst / scale);
  EXPECT_GT(checked, 50);
  EXPECT_LT(worst, 1e-10 * scale);
}

TEST(Estimator, WithoutTheRingRuleCrackedFacetsAreNotShared)
{
  // the control: each grain dropping only its own broken partners from its rings, the two
  // sides of a facet next to a crack interpolate differently (what the rule prevents)
  const Cells &c = box_cells();
  const std::vector<EstimatorWeights> W = cracked_weights(c, crack(c, 12, 5, false));
  int compared = 0;
  const double mis = shared_mismatch(c, W, &compared);
  std::printf("own broken partners only: worst interpolation mismatch %.2e\n", mis);
  EXPECT_GT(mis, 1e-3);
}

TEST(Estimator, SurfaceTensorIsTheVolumeNoSpringSpans)
{
  // Under a uniform strain the lattice's energy is 1/2 E_R tr(eps^2 sum_bonds A h n (x) n)
  // (normal and shear springs E_R A / h, jump eps h n), and sum_bonds A h n (x) n is
  // sum_i (V_i I - S_i): S (surface_tensor) is exactly the volume between the surface
  // grains' nuclei and the surface, and, with cut facets, between a crack's two nuclei,
  // which fix fictitious-stress's 'slivers yes' gives the lattice's energy back.
  const Cells &c = box_cells();
  const int n = (int) c.poly.size();
  auto totals = [&](const std::set<std::pair<int, int>> &cracked) {
    Mat3 grains = Mat3::Zero(), bonds = Mat3::Zero();
    double vol = 0.0;
    int nsurf = 0;
    for (int i = 0; i < n; i++) {
      const int nf = (int) c.poly[i].faces.size();
      std::vector<char> cut(nf, 0);
      for (int f = 0; f < nf; f++) {
        const auto tag = c.poly[i].faces[f].tag;
        if (tag <= 0) continue;
        const int k = (int) tag - 1;
        cut[f] = cracked.count({std::min(i, k), std::max(i, k)}) ? 1 : 0;
        if (k > i && !cut[f]) {
          const FacetProperties fp = c.poly[i].facet(f);
          bonds += fp.area * c.h[i][f] * fp.normal * fp.normal.transpose();
        }
      }
      EstimatorInput in;
      in.cut = &cut;
      const EstimatorWeights W = estimator_weights(c.poly[i], c.h[i], in);
      EXPECT_LT((W.surface - surface_tensor(c.poly[i], c.h[i], &cut)).norm(),
                1e-15 * W.volume);
      bool surf = false;
      for (int f = 0; f < nf; f++) surf = surf || c.poly[i].faces[f].tag <= 0 || cut[f];
      if (!surf) EXPECT_EQ(W.surface.norm(), 0.0);
      nsurf += surf;
      grains += W.volume * Mat3::Identity() - W.surface;
      vol += W.volume;
    }
    std::printf("%zu cracked facets, %d grains with a surface: |bonds - grains| / V = %.2e, "
                "tr(sum S) / 3V = %.3f\n", cracked.size(), nsurf,
                (bonds - grains).cwiseAbs().maxCoeff() / vol,
                (vol * 3.0 - grains.trace()) / (3.0 * vol));
    EXPECT_LT((bonds - grains).cwiseAbs().maxCoeff(), 1e-12 * vol);
    return (vol * 3.0 - grains.trace()) / (3.0 * vol);
  };
  const double intact = totals({});
  // the slivers of a 1000-grain box: a sizeable fraction of its volume
  EXPECT_GT(intact, 0.02);
  // crack 40 facets: each adds its bond's A h n (x) n to the grains' sums of S
  std::set<std::pair<int, int>> cracked;
  for (int i = 0; i < n && (int) cracked.size() < 40; i += 7)
    for (const auto &f : c.poly[i].faces)
      if (f.tag > 0 && (int) f.tag - 1 != i) {
        cracked.insert({std::min(i, (int) f.tag - 1), std::max(i, (int) f.tag - 1)});
        break;
      }
  EXPECT_GT(totals(cracked), intact);
}
