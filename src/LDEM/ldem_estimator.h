/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   The strain estimator of the symmetric fictitious stress: one weight
   vector g_ij per bonded neighbour j of grain i, so that

       V_i eps_i = sym( sum_j u_ij (x) g_ij ),

   u_ij the displacement of nucleus j relative to nucleus i, seen from the
   grain's body frame.  The vectors come from the divergence theorem over
   the grain's own polyhedron, V grad u = sum_f A_f u(c_f) (x) n_f, with the
   displacement at each facet centroid c_f interpolated from nuclei:

     - an interior facet (between i and k): u(c_f) = sum_m psi_m u_m over
       i, k and the ring of grains around the facet (the neighbours across
       its edges), psi = (1/2, 1/2, 0, ...) plus the least-norm correction
       that reproduces c_f exactly (sum psi = 1, sum psi x_m = c_f).  The
       weights depend only on the facet and the ring, so grain k computes
       the same ones, and the two cells' facet terms cancel in sums over
       grains: this is what makes uniform stress an equilibrium state.
     - a surface facet, or an interior facet whose ring does not span its
       plane (at a specimen edge): the grain's own least-squares gradient,
       u(c_f) = G_i (c_f - x_i).

   Both interpolations reproduce affine fields, so the estimator is exact
   for them (sum_j d_ij (x) g_ij = V_i I on every grain, surface grains
   included).

   After ruptures: a broken facet is a surface face of both its grains
   (EstimatorInput::cut), and a grain m leaves the ring of facet (i, k) if
   either of the bonds (i, m) and (k, m) is broken (EstimatorInput::drop):
   the ring then depends on both grains' broken facets, so i and k still
   compute the same interpolation of their shared facet, and uniform stress
   stays an equilibrium of every grain more than two layers from a crack or
   the surface.

   surface_tensor: the volume no spring spans (the fix's 'slivers yes' gives
   it the lattice's energy back).
   LAMMPS-free; unit-tested in unittest/test_estimator.cpp.
------------------------------------------------------------------------- */

#ifndef LDEM_ESTIMATOR_H
#define LDEM_ESTIMATOR_H

#include "ldem_polyhedron.h"

#include <utility>
#include <vector>

namespace LDEM {

struct EstimatorWeights {
  std::vector<Vec3> g;    // per face of the polyhedron: the vector of the neighbour across
                          // it, body frame (zero on surface faces)
  int shared = 0;         // interior facets with the two-sided (shared) interpolation
  int one_sided = 0;      // interior facets interpolated from the grain's own gradient
  double residual = 0.0;  // max |sum_j d_ij (x) g_ij - V I| / V (round-off for a closed cell)
  double volume = 0.0;    // volume of the polyhedron
  // the grain's volume tensor beyond its bonds (surface_tensor, with the same cut faces)
  Mat3 surface = Mat3::Zero();
  bool ok = false;        // false: the interior faces do not span 3D (no estimate)
  // with EstimatorInput::psi: per face, the interpolation of u at its centroid as
  // (neighbour ID, weight) pairs, ID 0 for the grain itself, and whether it is the
  // shared (two-sided) form
  std::vector<std::vector<std::pair<long, double>>> psi;
  std::vector<char> two_sided;
};

struct EstimatorInput {
  double ring_tol = 1e-6;    // smallest singular value, relative to the largest, of a
                             // facet's interpolation constraints for the shared form
  // per face: the facet's bond is broken (the face counts as a surface face); may be null
  const std::vector<char> *cut = nullptr;
  // (f, l): face l's neighbour is no ring member of facet f (a broken bond between the
  // neighbour across f and the neighbour across l); may be null
  const std::vector<std::pair<int, int>> *drop = nullptr;
  // the largest Frobenius condition number |M| |M^-1| of the grain's least-squares matrix
  // M = sum A/h d (x) d over its interior faces (the one-sided interpolation amplifies
  // the nuclei's noise by up to this much); above it the grain gets no weights
  double cond_max = 1e12;
  // the largest correction |delta| of a shared interpolation: a ring that needs more
  // (nearly degenerate, as after ruptures) amplifies the nuclei's displacements, and its
  // facet takes the one-sided form (both sides decide alike: they solve the same problem)
  double delta_max = 5.0;
  bool psi = false;          // fill EstimatorWeights::psi
};

/* The part of a grain's volume tensor V I = sum_f A_f (c_f - P) (x) n_f (P the
   nucleus; divergence theorem) that lies beyond its bonds: the same sum, symmetrized,
   over the faces with no intact bond (surface faces; with cut, the broken facets too).
   A bond's springs span the two nuclei, so under a uniform strain the lattice counts
   V I minus this per grain: the slivers between the surface nuclei and the surface carry
   no spring.  Zero for a grain whose faces are all intact bonds. */
Mat3 surface_tensor(const ConvexPolyhedron &poly, const std::vector<double> &h,
                    const std::vector<char> *cut = nullptr);

/* Weights of one grain from its polyhedron (body frame, faces tagged with
   the neighbour ID, <= 0 on the surface) and the nucleus distances h
   (per face).  ring_tol: smallest singular value, relative to the largest,
   of a facet's interpolation constraints for the shared form. */
EstimatorWeights estimator_weights(const ConvexPolyhedron &poly, const std::vector<double> &h,
                                   double ring_tol = 1e-6);
EstimatorWeights estimator_weights(const ConvexPolyhedron &poly, const std::vector<double> &h,
                                   const EstimatorInput &in);

}    // namespace LDEM

#endif
