/* ----------------------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)
   Geometry of a grain split (see ldem_split.h).
------------------------------------------------------------------------- */

#include "ldem_split.h"

#include <cmath>
#include <limits>

using namespace LDEM;

Mat3 LDEM::facet_second_moment(const FacetProperties &fp)
{
  return fp.Jss * fp.s * fp.s.transpose() + fp.Jtt * fp.t * fp.t.transpose() +
      fp.Jst * (fp.s * fp.t.transpose() + fp.t * fp.s.transpose());
}

SplitGeometry LDEM::split_polyhedron(const ConvexPolyhedron &poly, const Vec3 &a, double eps)
{
  SplitGeometry g;
  if (poly.empty() || !(a.norm() > 0.0)) return g;
  const Vec3 an = a.normalized();

  // carry each face's index through the clip in its tag; the cap gets CAP
  constexpr std::int64_t CAP = std::numeric_limits<std::int64_t>::min();
  ConvexPolyhedron tagged = poly;
  for (int f = 0; f < (int) tagged.faces.size(); f++) tagged.faces[f].tag = f;

  for (int side = 0; side < 2; side++) {
    SplitChild &c = g.child[side];
    ConvexPolyhedron p = tagged;
    // child 0 keeps a.x <= 0, child 1 keeps a.x >= 0
    const bool changed = p.clip(side == 0 ? an : Vec3(-an), 0.0, CAP, eps);
    if (!changed || p.faces.size() < 4) return g;
    const MassProperties mp = p.mass_properties();
    if (!(mp.volume > 0.0)) return g;
    c.volume = mp.volume;
    c.centroid = mp.centroid;
    const PrincipalAxes pa = principal_axes(mp.inertia);
    c.axes = pa.R;
    c.moments = pa.moments;
    for (int f = 0; f < (int) p.faces.size(); f++) {
      const std::int64_t t = p.faces[f].tag;
      c.origin.push_back(t == CAP ? -1 : (int) t);
      if (t == CAP) c.cap = f;
      c.face_parent.push_back(p.facet(f));
    }
    if (c.cap < 0) return g;
    // own frame: p_child = axes^T (p_parent - centroid); tags back to the parent's
    c.poly.faces = p.faces;
    for (int f = 0; f < (int) p.faces.size(); f++)
      c.poly.faces[f].tag = c.origin[f] >= 0 ? poly.faces[c.origin[f]].tag : 0;
    c.poly.verts.reserve(p.verts.size());
    for (const Vec3 &v : p.verts) c.poly.verts.push_back(c.axes.transpose() * (v - c.centroid));
    c.inscribed = c.poly.inscribed_radius(Vec3::Zero());
    c.circumscribed = c.poly.max_distance(Vec3::Zero());
    if (!(c.inscribed > 0.0)) return g;
  }
  g.ok = true;
  return g;
}
