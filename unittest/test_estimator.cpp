// Weights of the symmetric strain estimator (src/LDEM/ldem_estimator.*): exact for affine
// fields on every grain, and the shared facet interpolation makes uniform stress an
// equilibrium state of every interior grain (sum_k g_jk - g_kj = 0).
#include "ldem_estimator.h"
#include "ldem_voronoi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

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
