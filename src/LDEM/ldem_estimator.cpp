/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   Weights of the symmetric strain estimator (see ldem_estimator.h)
------------------------------------------------------------------------- */

#include "ldem_estimator.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

using namespace LDEM;

Mat3 LDEM::surface_tensor(const ConvexPolyhedron &poly, const std::vector<double> &h,
                          const std::vector<char> *cut)
{
  Mat3 S = Mat3::Zero();
  const int nf = (int) poly.faces.size();
  if (nf == 0 || (int) h.size() != nf || (cut && (int) cut->size() != nf)) return S;
  const Vec3 P = nucleus_from_faces(poly, h);
  for (int f = 0; f < nf; f++) {
    if (poly.faces[f].tag > 0 && h[f] > 0.0 && !(cut && (*cut)[f])) continue;
    const FacetProperties fp = poly.facet(f);
    S += fp.area * (fp.centroid - P) * fp.normal.transpose();
  }
  return 0.5 * (S + S.transpose());
}

EstimatorWeights LDEM::estimator_weights(const ConvexPolyhedron &poly, const std::vector<double> &h,
                                         double ring_tol)
{
  EstimatorInput in;
  in.ring_tol = ring_tol;
  return estimator_weights(poly, h, in);
}

EstimatorWeights LDEM::estimator_weights(const ConvexPolyhedron &poly, const std::vector<double> &h,
                                         const EstimatorInput &in)
{
  const double ring_tol = in.ring_tol;
  EstimatorWeights W;
  const int nf = (int) poly.faces.size();
  W.g.assign(nf, Vec3::Zero());
  if (nf == 0 || (int) h.size() != nf) return W;

  std::vector<FacetProperties> fp(nf);
  for (int f = 0; f < nf; f++) fp[f] = poly.facet(f);
  const Vec3 P = nucleus_from_faces(poly, h);
  // volume by the divergence theorem about the nucleus (the same closed surface the
  // estimator integrates over)
  double V = 0.0;
  for (int f = 0; f < nf; f++) V += fp[f].area * fp[f].normal.dot(fp[f].centroid - P) / 3.0;
  W.volume = V;
  if (!(V > 0.0)) return W;

  if (in.cut && (int) in.cut->size() != nf) return W;
  auto interior = [&](int f) {
    return poly.faces[f].tag > 0 && h[f] > 0.0 && fp[f].area > 0.0 && !(in.cut && (*in.cut)[f]);
  };
  auto dropped = [&](int f, int l) {
    if (!in.drop) return false;
    for (const auto &p : *in.drop)
      if (p.first == f && p.second == l) return true;
    return false;
  };
  if (in.psi) {
    W.psi.assign(nf, {});
    W.two_sided.assign(nf, 0);
  }
  std::vector<Vec3> d(nf, Vec3::Zero());    // neighbour nucleus - own nucleus
  Mat3 M = Mat3::Zero();
  for (int f = 0; f < nf; f++)
    if (interior(f)) {
      d[f] = h[f] * fp[f].normal;
      M += (fp[f].area / h[f]) * d[f] * d[f].transpose();
    }
  Eigen::SelfAdjointEigenSolver<Mat3> es(M);
  const Vec3 ev = es.eigenvalues();
  if (!(ev(0) > 1e-12 * ev(2))) return W;
  if (!(ev.norm() * ev.cwiseInverse().norm() <= in.cond_max)) return W;
  const Mat3 Minv = M.inverse();

  // faces across each edge
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (int f = 0; f < nf; f++) {
    const auto &v = poly.faces[f].v;
    for (std::size_t k = 0; k < v.size(); k++) {
      const int a = v[k], b = v[(k + 1) % v.size()];
      edges[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  }

  // u(c_f) from the grain's own least-squares gradient: psi_l = w_l d_l . M^-1 (c_f - P)
  auto one_sided = [&](int f) {
    const Vec3 v = Minv * (fp[f].centroid - P);
    const Vec3 An = fp[f].area * fp[f].normal;
    double own = 1.0;
    for (int l = 0; l < nf; l++)
      if (interior(l)) {
        const double psi = (fp[l].area / h[l]) * d[l].dot(v);
        W.g[l] += psi * An;
        own -= psi;
        if (in.psi) W.psi[f].push_back({(long) poly.faces[l].tag, psi});
      }
    if (in.psi) W.psi[f].push_back({0, own});
  };

  for (int f = 0; f < nf; f++) {
    if (!interior(f)) {
      one_sided(f);
      continue;
    }
    // the ring: interior faces across the edges of f
    std::vector<int> ring;
    const auto &v = poly.faces[f].v;
    for (std::size_t k = 0; k < v.size(); k++) {
      const int a = v[k], b = v[(k + 1) % v.size()];
      for (int l : edges[{std::min(a, b), std::max(a, b)}])
        if (l != f && interior(l) && !dropped(f, l) &&
            std::find(ring.begin(), ring.end(), l) == ring.end())
          ring.push_back(l);
    }
    // members: this grain, the neighbour across f, the ring; positions relative to the
    // nuclei midpoint, in units of h_f
    const int m = 2 + (int) ring.size();
    const double ih = 1.0 / h[f];
    Eigen::MatrixXd C(4, m);
    auto column = [&](int j, const Vec3 &r) {
      C(0, j) = 1.0;
      for (int k = 0; k < 3; k++) C(1 + k, j) = r(k) * ih;
    };
    column(0, -0.5 * d[f]);
    column(1, 0.5 * d[f]);
    for (int j = 0; j < (int) ring.size(); j++) column(2 + j, d[ring[j]] - 0.5 * d[f]);
    const Vec3 t = (fp[f].centroid - P - 0.5 * d[f]) * ih;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(C, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const auto &sv = svd.singularValues();
    if (m < 4 || !(sv(3) > ring_tol * sv(0))) {
      W.one_sided++;
      one_sided(f);
      continue;
    }
    Eigen::Vector4d b(0.0, t(0), t(1), t(2));
    const Eigen::VectorXd delta = svd.solve(b);    // least-norm correction of (1/2, 1/2, 0...)
    if (!(delta.cwiseAbs().maxCoeff() <= in.delta_max)) {
      W.one_sided++;
      one_sided(f);
      continue;
    }
    const Vec3 An = fp[f].area * fp[f].normal;
    W.g[f] += (0.5 + delta(1)) * An;
    for (int j = 0; j < (int) ring.size(); j++) W.g[ring[j]] += delta(2 + j) * An;
    if (in.psi) {
      W.two_sided[f] = 1;
      W.psi[f].push_back({0, 0.5 + delta(0)});
      W.psi[f].push_back({(long) poly.faces[f].tag, 0.5 + delta(1)});
      for (int j = 0; j < (int) ring.size(); j++)
        W.psi[f].push_back({(long) poly.faces[ring[j]].tag, delta(2 + j)});
    }
    W.shared++;
  }

  // exactness for affine fields: sum_j d_j (x) g_j = V I
  Mat3 S = Mat3::Zero();
  for (int f = 0; f < nf; f++)
    if (interior(f)) S += d[f] * W.g[f].transpose();
  W.residual = (S - V * Mat3::Identity()).cwiseAbs().maxCoeff() / V;
  W.surface = surface_tensor(poly, h, in.cut);
  W.ok = true;
  return W;
}
