/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Geometry of a grain split: a convex polyhedron (body frame, centroid at
   the origin) cut by the plane through its centroid with unit normal a into
   two children.  Child 0 is the part on the side a.x <= 0, child 1 the part
   on a.x >= 0; the cap (the cleavage facet between them) is the last face of
   each child.  For each child: volume, centroid and principal axes in the
   parent's body frame, principal moments (unit density), the polyhedron in
   its own principal body frame, and for each of its faces the index of the
   parent face it comes from (-1: the cap).  A parent face that both children
   inherit is cut; the properties of each part (parent frame) are kept so that
   the bond across it can be split.  No LAMMPS dependency (unit-tested).
------------------------------------------------------------------------- */

#ifndef LDEM_SPLIT_H
#define LDEM_SPLIT_H

#include "ldem_polyhedron.h"

#include <vector>

namespace LDEM {

struct SplitChild {
  ConvexPolyhedron poly;           // own body frame (principal axes, centroid at origin)
  std::vector<int> origin;         // per face: parent face index, -1 for the cap
  std::vector<FacetProperties> face_parent;    // per face: properties in the parent frame
  double volume = 0.0;
  Vec3 centroid = Vec3::Zero();    // in the parent body frame
  Mat3 axes = Mat3::Identity();    // columns: principal axes in the parent frame (det +1)
  Vec3 moments = Vec3::Zero();     // principal moments of inertia, unit density
  double inscribed = 0.0;          // largest sphere about the centroid inside the child
  double circumscribed = 0.0;      // farthest vertex from the centroid
  int cap = -1;                    // index of the cap face
};

struct SplitGeometry {
  bool ok = false;
  SplitChild child[2];
};

/* Split poly (centroid at the origin) by the plane a.x = 0 (a: unit normal).
   eps: vertices closer than eps to the plane count as on it.  ok is false
   if the plane misses the polyhedron or a child is degenerate. */
SplitGeometry split_polyhedron(const ConvexPolyhedron &poly, const Vec3 &a, double eps);

// area second-moment tensor int (x - c)(x - c)^T dA of a facet about its centroid
Mat3 facet_second_moment(const FacetProperties &fp);

}    // namespace LDEM

#endif
