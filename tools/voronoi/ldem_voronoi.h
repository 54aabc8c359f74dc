/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   ldem-voronoi core: bounded Voronoi tessellation of a box or a cylinder
   (a right prism of M sides), Lloyd relaxation, grain properties and the
   LDEM data-file / VTK writers.  CGAL is used only inside
   ldem_voronoi_tessellate.cpp; this header needs Eigen and the LDEM
   geometry kernel only.
------------------------------------------------------------------------- */

#ifndef LDEM_VORONOI_H
#define LDEM_VORONOI_H

#include "ldem_polyhedron.h"

#include <cstdint>
#include <string>
#include <vector>

namespace LDEM {
namespace Voronoi {

/* The specimen.  A box [-L/2, L/2] centred at the origin, or a cylinder of
   diameter D and height H (axis z, centred at the origin) represented by a
   right prism of `sides` faces.  Equal-area prism (default): the circumradius
   rc = R sqrt(2 pi / (M sin(2 pi / M))) gives the prism the cylinder's exact
   volume; inscribed prism: rc = R. */
struct Domain {
  enum Kind { BOX, CYLINDER };
  Kind kind = BOX;
  Vec3 L = Vec3(1, 1, 1);    // box edge lengths
  double D = 1.0, H = 1.0;   // cylinder diameter and height
  int sides = 64;
  bool inscribed = false;
  // box only: periodic along x, y, z (--periodic).  The cells are those of the
  // seeds and all their periodic images; a facet across the boundary carries
  // the original neighbour's ID, and the box has no surface faces there.
  bool periodic[3] = {false, false, false};
  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
  // the image of x nearest the box along the periodic directions: x wrapped into [-L/2, L/2)
  Vec3 wrap(const Vec3 &x) const;
  // d reduced to its minimum image along the periodic directions
  Vec3 minimum_image(const Vec3 &d) const;

  static Domain box(double lx, double ly, double lz);
  static Domain cylinder(double d, double h, int sides = 64, bool inscribed = false);

  double circumradius() const;      // prism circumradius rc
  double apothem() const;           // rc cos(pi/M)
  double exact_volume() const;      // box volume or pi R^2 H (the true cylinder)
  double polyhedron_volume() const; // box volume or the prism's volume (analytic)
  double size() const;              // largest extent (scale for tolerances)
  Vec3 bbox_lo() const;             // bounding box of the specimen (and of its prism)
  Vec3 bbox_hi() const;
  ConvexPolyhedron polyhedron() const;    // ConvexPolyhedron::box or ::prism
  bool inside(const Vec3 &p) const;       // p strictly inside the polyhedron
  // the half-spaces n.x <= d bounding the domain, with their tags
  struct Plane {
    Vec3 n;
    double d;
    std::int64_t tag;
  };
  std::vector<Plane> planes() const;
};

std::vector<Vec3> random_seeds(const Domain &dom, int n, std::uint64_t seed);

/* A graded grain-size field (--grade): fine grains of size s0 within r0 of
   the point p, growing outwards by the factor `growth` from one grain to the
   next along a ray, up to ratio * s0.  A geometric progression of sizes
   s0, s0 g, s0 g^2, ... laid end to end puts the grain of size s0 g^k at the
   distance s0 (g^k - 1)/(g - 1) from the fine zone, i.e. its size is
   s0 + (g - 1) x that distance; hence the closed form

       s(x) = min(ratio s0, s0 + (growth - 1) max(0, |x - p| - r0)).

   The seed density is 1/s(x)^3 (N = the integral of 1/s^3 over the specimen,
   so that s is the cube root of the local mean grain volume, as L of
   --grain-size); the Lloyd centroids are weighted by 1/s(x)^lloyd_exponent.
   5 = d + 2 is the exponent of a centroidal Voronoi tessellation in 3-D: its
   cells have the diameter ~ rho^(-1/(d+2)), so weighting by 1/s^5 keeps the
   sizes s(x), whereas 1/s^3 would flatten them to s^(3/5).  s0 <= 0: no grading. */
struct Grading {
  Vec3 p = Vec3::Zero();     // the point (m)
  double r0 = 0.0;           // radius of the fine zone (m)
  double ratio = 1.0;        // largest / finest size (>= 1)
  double growth = 1.2;       // size ratio of neighbouring grains in the transition (> 1)
  double s0 = 0.0;           // finest size (m); <= 0: uniform (no grading)
  double lloyd_exponent = 5.0;

  bool active() const { return s0 > 0.0; }
  double r_cap() const { return r0 + (ratio - 1.0) * s0 / (growth - 1.0); }    // s = ratio s0 beyond
  double size(const Vec3 &x) const
  {
    const double t = (x - p).norm() - r0;
    if (t <= 0.0) return s0;
    const double s = s0 + (growth - 1.0) * t;
    return s < ratio * s0 ? s : ratio * s0;
  }
  // (s0/s(x))^lloyd_exponent in (0, 1]: the weight of the Lloyd centroids
  double lloyd_weight(const Vec3 &x) const;
};

/* Throws std::runtime_error with a message naming the bad value: r0 > 0,
   ratio >= 1, growth > 1, and p inside or on the boundary of the specimen
   (for a cylinder: of the cylinder or of its prism). */
void check_grading(const Domain &dom, const Grading &g);
// the expected number of grains, the integral of 1/s(x)^3 over the specimen (g.s0 > 0)
double graded_count(const Domain &dom, const Grading &g);
// the s0 that makes graded_count = n (bisection); g.s0 is ignored
double graded_s0(const Domain &dom, const Grading &g, double n);
/* n seeds with density proportional to 1/s(x)^3: uniform points in the
   specimen (as random_seeds) kept with probability (s0/s(x))^3.  Throws when
   the acceptance rate would need more than ~2e9 draws. */
std::vector<Vec3> graded_seeds(const Domain &dom, const Grading &g, int n, std::uint64_t seed);
/* the centroid of a convex cell weighted by g.lloyd_weight (tetrahedra from
   the vertex mean, a 4-point degree-2 rule each: exact for a weight linear
   over each tetrahedron); mass (optional) = the integral of the weight */
Vec3 weighted_centroid(const ConvexPolyhedron &c, const Grading &g, double *mass = nullptr);
// box only: nx*ny*nz seeds at the centres of a regular grid of cells
std::vector<Vec3> lattice_seeds(const Domain &dom, int nx, int ny, int nz);

struct TessellationStats {
  double t_delaunay = 0.0;    // s, summed over all tessellations
  double t_cells = 0.0;       // s, summed over all tessellations (clipping)
  double t_lloyd = 0.0;       // s, wall time of the Lloyd iterations
  double t_final = 0.0;       // s, wall time of the final tessellation + clean-up
  int lloyd_iterations = 0;
  int removed_small = 0;      // faces below min_area removed (counted per grain side)
  int dropped_unmatched = 0;  // interior facets present on one side only, dropped (pairs)
  double dropped_max_area = 0.0;    // largest facet area dropped for either reason
  double min_area = 0.0;      // the area threshold used
};

struct Tessellation {
  Domain domain;
  std::vector<Vec3> seeds;                // final nuclei (the seeds of the final cells)
  std::vector<ConvexPolyhedron> cells;    // face tags: neighbour grain ID (1-based) or < 0
  TessellationStats stats;
};

struct TessellateOptions {
  int lloyd = 10;
  int threads = 0;    // 0: std::thread::hardware_concurrency()
  Grading grading;    // active(): the Lloyd centroids are weighted by it
  std::vector<int> pinned;    // seeds the Lloyd iterations leave where they are
};

/* Delaunay (CGAL) -> neighbour lists -> each cell = domain clipped by the
   bisectors (nearest first).  `lloyd` centroidal iterations first, each
   moving every seed (but the opt.pinned ones) to its cell's centroid
   (weighted by opt.grading when it is active).  Then faces of area below
   min_area = 1e-14 (V/N)^(2/3) are removed and interior facets are made
   consistent (face tag j on grain i <=> face tag i on grain j; a facet
   present on one side only is dropped on both).  Throws std::runtime_error
   on failure (e.g. coincident seeds). */
Tessellation tessellate(const Domain &dom, std::vector<Vec3> seeds,
                        const TessellateOptions &opt = TessellateOptions());

// centroids (and volumes) of the cells of `seeds` without the final clean-up
// (weighted by *grading when it is given and active; volume stays the plain volume)
void cell_centroids(const Domain &dom, const std::vector<Vec3> &seeds, int threads,
                    std::vector<Vec3> &centroid, std::vector<double> &volume,
                    TessellationStats *stats = nullptr, const Grading *grading = nullptr);

/* ---------------------------------------------------------------------- */
// grains and output

struct Grain {
  double volume = 0.0, mass = 0.0, radius = 0.0;
  Vec3 x = Vec3::Zero();                  // centroid
  Vec3 moments = Vec3::Zero();            // principal moments (kg m^2)
  double q[4] = {1, 0, 0, 0};             // body -> lab
  Vec3 cleavage = Vec3(0, 0, 1);          // unit normal, lab frame
  int type = 1;
  std::vector<double> h;                  // per face of the cell
};

struct GrainOptions {
  double density = 2500.0;
  Vec3 cleavage = Vec3(0, 0, 1);
  double cleavage_scatter_deg = 0.0;
  int ntypes = 1;
  std::vector<double> type_fractions;     // empty: equal
  std::uint64_t seed = 1;
};

// cleavage normals from the options
Vec3 cleavage_from_dip(double dip_deg, double dipdir_deg);
Vec3 cleavage_from_axis_angle(char axis, double theta_deg);

std::vector<Grain> make_grains(const Tessellation &tess, const GrainOptions &opt);

struct Bond {
  int i, j;    // 1-based, i < j
};
std::vector<Bond> make_bonds(const Tessellation &tess);

struct Summary {
  int grains = 0, bonds = 0;
  double mean_bonds = 0.0;
  double volume = 0.0, exact_volume = 0.0, volume_rel_error = 0.0;
  double polyhedron_volume = 0.0, polyhedron_rel_error = 0.0;
  double area_min = 0.0, area_mean = 0.0, area_max = 0.0;    // interior facets
  double h_min = 0.0, h_mean = 0.0, h_max = 0.0;             // interior facets
  double max_area_vector_rel = 0.0;    // max_cells |sum A n| / sum A
  int vertices = 0, faces = 0;
};
Summary summarize(const Tessellation &tess, const std::vector<Grain> &grains);

/* Write the LDEM data file (doc/data_format.md).  `cmdline` goes on the first
   line.  Returns false (with a message in err) on I/O failure. */
bool write_data(const std::string &file, const std::string &cmdline, const Tessellation &tess,
                const std::vector<Grain> &grains, std::string &err);
bool write_vtk(const std::string &file, const Tessellation &tess,
               const std::vector<Grain> &grains, std::string &err);

double peak_rss_mb();    // getrusage ru_maxrss

}    // namespace Voronoi
}    // namespace LDEM

#endif
