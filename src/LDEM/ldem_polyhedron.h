/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Geometry kernel: convex polyhedra (Voronoi grains) and their facets.
   No LAMMPS dependency: used by the LAMMPS styles, by the ldem-voronoi
   pre-processor and by the unit tests, so that all three compute facet and
   mass properties with the same code.
------------------------------------------------------------------------- */

#ifndef LDEM_POLYHEDRON_H
#define LDEM_POLYHEDRON_H

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace LDEM {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/* Properties of one planar polygonal facet.
   (s, t) is an in-plane frame with n = s x t (right-handed, n outward);
   s is the principal axis of the larger in-plane second moment.
   Jss = int s^2 dA, Jtt = int t^2 dA, Jst = int s t dA, about the centroid
   (Jst is zero to round-off in the principal frame; it is kept so that a
   facet given in any in-plane frame is handled the same way).
   Bending stiffness about s uses Jtt, about t uses Jss, the coupling -Jst;
   the polar moment is J = Jss + Jtt. */
struct FacetProperties {
  double area = 0.0;
  Vec3 centroid = Vec3::Zero();
  Vec3 normal = Vec3::Zero();
  Vec3 s = Vec3::Zero(), t = Vec3::Zero();
  double Jss = 0.0, Jtt = 0.0, Jst = 0.0;
};

/* Volume integrals of a solid of unit density. */
struct MassProperties {
  double volume = 0.0;
  Vec3 centroid = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();    // inertia tensor about the centroid (unit density)
};

/* Principal axes of an inertia tensor: inertia = R diag(moments) R^T,
   R a proper rotation (det +1) with columns = principal axes. */
struct PrincipalAxes {
  Vec3 moments = Vec3::Zero();
  Mat3 R = Mat3::Identity();
};

/* A convex polyhedron stored as vertices and faces; each face is a loop of
   vertex indices, counter-clockwise seen from outside (so the right-hand
   normal points outward), with an integer tag (for a Voronoi cell: the ID of
   the neighbouring grain, or a non-positive boundary tag). */
class ConvexPolyhedron {
 public:
  struct Face {
    std::vector<int> v;
    std::int64_t tag = 0;
  };

  std::vector<Vec3> verts;
  std::vector<Face> faces;

  // axis-aligned box [lo, hi]; face tags: -1..-6 for -x,+x,-y,+y,-z,+z
  static ConvexPolyhedron box(const Vec3 &lo, const Vec3 &hi);
  // right prism around the z axis through (cx, cy): a regular polygon of
  // nsides with circumradius rc, from zlo to zhi; side faces tag -10,
  // bottom -5, top -6
  static ConvexPolyhedron prism(double cx, double cy, double rc, double zlo, double zhi,
                                int nsides);

  bool empty() const { return faces.empty(); }

  /* Keep the half-space {x : n.x <= d}; the new face gets `tag`.
     Vertices within eps of the plane count as on it (no sliver faces).
     Returns true if the polyhedron changed. */
  bool clip(const Vec3 &n, double d, std::int64_t tag, double eps);

  // drop faces whose area is below min_area and vertices no face uses
  void remove_small_faces(double min_area);

  FacetProperties facet(int f) const;
  MassProperties mass_properties() const;
  Vec3 area_vector_sum() const;    // sum_f A_f n_f (zero for a closed polyhedron)
  double inscribed_radius(const Vec3 &p) const;    // min distance from p to the face planes
  double max_distance(const Vec3 &p) const;        // max distance from p to a vertex

  // flat encoding: [nv, nf, xyz*nv, then per face: tag, nvf, indices...]
  void encode(std::vector<double> &out) const;
  // returns false if the buffer is malformed
  bool decode(const double *buf, int n);
  int encoded_size() const;
};

FacetProperties polygon_properties(const std::vector<Vec3> &loop);

/* Voronoi nucleus of a cell: the point at distance h_f / 2 inside every face
   plane (least squares; exact for a Voronoi cell whose h_f are the nucleus
   distances across its faces, twice the nucleus-plane distance on surface
   faces). */
Vec3 nucleus_from_faces(const ConvexPolyhedron &poly, const std::vector<double> &h);
PrincipalAxes principal_axes(const Mat3 &inertia);

// quaternion (w, x, y, z) of a rotation matrix and back (LAMMPS ordering)
void rotation_to_quat(const Mat3 &R, double q[4]);
Mat3 quat_to_rotation(const double q[4]);

}    // namespace LDEM

#endif
