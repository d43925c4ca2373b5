#pragma once
/// \file
/// `ararat dem-check`: the height-field primitive (geometry/height_field.hpp) checked against
/// CGAL, an independent exact reference (implemented in libararat/src/cgal/dem_check.cpp; CGAL
/// stays inside that file; docs/terrain.md has the command and a measured report).
///
/// **The reference.** A DEM grid (DemGrid: the arguments of HeightField's constructor in std
/// types) is built as a HeightField and, separately, as CGAL's 2.5-D triangulation of the same
/// points: the vertices are HeightField::vertex(i, j) (Reals, converted to double exactly),
/// triangulated in their xy projection by CGAL::Constrained_Delaunay_triangulation_2 over
/// CGAL::Projection_traits_xy_3<Epick> (exact predicates). Plain Delaunay would not do: the four
/// corners of a cell are an exact rectangle, hence co-circular, and either diagonal is Delaunay.
/// CGAL breaks the tie by a symbolic perturbation, which (measured, tests/unit/
/// test_cgal_dem_check.cpp) splits every cell of a north-up grid (dx > 0 > dy) along a-c like the
/// HeightField but every cell along b-d when x and y grow together (dx, dy > 0): agreement would
/// be a coincidence of the orientation. So every non-hole cell's a-c diagonal, sample (i, j) to
/// (i+1, j+1), is inserted as a constraint, and the faces inside non-hole cells are checked to be
/// exactly each cell's (a, b, c) and (a, c, d) (triangulation_mismatches). Faces of hole cells, and
/// those the triangulation puts across holes and concavities of the samples' hull, are not part
/// of the surface.
///
/// **Area.** HeightField::area() against the sum over CGAL's surface faces of their exact areas,
/// each enclosed by interval arithmetic on the squared area (exact rationals when the interval is
/// wide), summed with compensated summation (cgal_area_uncertainty bounds the result's relative
/// error, ~4e-16). The tolerance is the a-priori bound on area()'s own rounding
/// (DemCheckReport::area_tolerance, ~3.5e-13 for 1024 x 1024), not an arbitrary epsilon: one
/// missing cell of a 1024 x 1024 DEM changes the area by about one part in 1e6 (1 / 1046529 for
/// equal cells), and one height one float ulp off in the tests' rough 64 x 64 DEM by 4.2e-12, so
/// a bound of 1e-6 would see neither.
///
/// **Rays.** An AABB tree over CGAL's surface faces (CGAL::AABB_tree on Epick: its ray-box and
/// ray-triangle predicates are exact) lists every face a ray meets. For each, the ray's crossing
/// of its plane is t = N / D with N = n.(a - o), D = n.d, n = (b - a) x (c - a): polynomials in
/// the doubles whose signs and whose order between faces are decided on intervals, or exactly
/// (CGAL's Mpzf) when intervals do not decide; a face whose plane holds the ray (D = 0) gives the
/// near end of the segment CGAL::intersection (Epeck) returns. Equal t are one hit (a point on an
/// edge or vertex shared by faces). t is then rounded to double (within 1e-12) and the point is
/// o + t d in double. Both sides see the same ray: the Real origin and direction, converted to
/// double exactly, t in (0, inf) (intersect()'s t_min = 0 excludes the origin).
///
/// **Ray classes** (RayClass; options.rays primary rays, shared equally): nadir rays over the
/// footprint widened by 5 % (misses outside and at the rim); oblique rays from above (zenith
/// 0-85 deg) aimed at random points of the DEM's box; rays through a random vertex *exactly*
/// (Real o and d with o + d equal to the vertex in exact arithmetic, verified: their length is
/// limited by the vertex's bits, see exact_vertex_rays); rays through a vertex in the vertical
/// plane of its row or column (d.y = 0 or d.x = 0 exactly: they run along the cell edges of that
/// line and hit on edges); rays through a vertex along a cell's diagonal or anti-diagonal in xy
/// (exactly along it when the grid's coordinates allow, exact_diagonal_rays); grazing rays,
/// elevation within 1 deg of horizontal (1/8 exactly horizontal), aimed at random points of the
/// surface from 1-30 cells away; rays from inside the box or below it (mostly under the
/// surface), in uniformly random directions. Every primary ray that hits is *re-launched* as a
/// renderer continues a path: from offset_ray_origin(p, p_error, ng, d) of its surface record, in
/// the same direction (class relaunch, compared like the others).
///
/// **Tolerance.** tol = 32 ulps (kMachineEps<Real>) of the ray's reach (the largest |box corner -
/// origin| on any axis): the watertight test decides from coordinates relative to the origin
/// rounded to Real, and the HeightField's traversal pads by the same amount. Features of CGAL's
/// answer smaller than tol are decided by rounding, so CGAL's first hits are skipped while they
/// are: on a face whose plane the origin is within tol of (whether the ray starts above or below
/// the plane is rounding, and the watertight test refuses t within its rounding bound of 0,
/// which along a grazing ray reaches far: a ray 2.3e-4 above a flat patch at a slope of 1e-5
/// is refused up to t = 77 while the crossing is at t = 23; origin_near_plane); touches (a
/// cluster of hits, each within tol of the next, that the ray leaves on the side of the surface
/// it came from, decided by exact orientation: a peak vertex or ridge edge grazed, or a dip into
/// the surface shorter than tol; touches); at the rim (within tol of the surface's boundary, the
/// DEM's border and the edges of holes, where a ray may pass just inside or just outside; rim).
/// The first other hit is *CGAL's hit*.
///
/// **Outcomes** of one ray:
/// - agree: neither hits; or both do and our hit triangle is within tol of CGAL's hit point, or
///   of one of the skipped hits before it (our triangle, or a neighbour across an edge or vertex
///   the point is within rounding of);
/// - miss (a leak): CGAL hits, we do not;
/// - false hit: we hit, CGAL has no hit, and the ray at our t is farther than tol from every CGAL
///   face near our cell; within tol, before CGAL's hit or without one, it is a marginal false hit
///   (a graze the exact ray just misses), tolerated;
/// - wrong hit: both hit, CGAL's point farther than tol from our triangle (wrong_hits_behind: ours
///   farther along, i.e. we went through the surface at CGAL's hit);
/// - in plane: CGAL's hit is a segment (the ray in a face's plane, e.g. a horizontal ray at the
///   height of a flat DEM; the watertight test reports no hit there), not compared;
/// - double hit (re-launched rays): our hit of the re-launched ray is on the first hit's triangle,
///   or within tol of the first hit point, and does not agree with CGAL's hit of that ray.
///
/// **Errors measured** where both hit and agree (and at wrong hits): |dz| and 3-D distance between
/// our surface point (SurfaceRecord::p) and CGAL's point, |t - t_cgal| / t_cgal, and the distance
/// of CGAL's point to our triangle as a fraction of tol. They are reported, not judged: a float
/// t of a ray from far away is off by its ulps times the ray's length, which a steep triangle
/// turns into a height error.
///
/// **Pass** (DemCheckReport::passed, the exit status of `ararat dem-check`): no triangulation
/// mismatch, |area relative error| <= area_tolerance, and no miss, wrong hit, false hit or double
/// hit in any class, relaunch included. Skipped hits, marginal false hits and in-plane rays are
/// reported only.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ararat::tools {

/// A DEM as HeightField's constructor takes it (geometry/height_field.hpp): the first pixel's
/// outer corner (x0, y0) already re-centred by the caller, signed spacing, nx x ny heights
/// (row-major, first row first, NaN = nodata), vertical scale and offset.
struct DemGrid {
    double x0 = 0, y0 = 0;
    double dx = 1, dy = -1;
    std::size_t nx = 0, ny = 0;
    std::vector<float> heights;
    double vertical_scale = 1.0;
    double z_offset = 0.0;
};

/// The ray classes, in report order (see the file comment).
enum class RayClass : int { nadir, oblique, vertex, edge, diagonal, grazing, inside, relaunch };
inline constexpr std::size_t kRayClassCount = 8;
/// "nadir", "oblique", "vertex", "edge", "diagonal", "grazing", "inside", "relaunch".
const char* ray_class_name(RayClass c);

struct DemCheckOptions {
    std::size_t rays = 100000;  ///< primary rays (re-launched ones come on top)
    std::uint64_t seed = 1;     ///< the rays are a function of (seed, ray index) only
    /// Insert the a-c diagonals as constraints. false: plain Delaunay, which picks its own
    /// diagonals in co-circular cells (for the negative control: mismatches and wrong hits).
    bool constrain_diagonals = true;
    std::size_t max_examples = 8;  ///< failing rays kept in the report (DemCheckReport::examples)
};

/// A ray that failed (a miss, false, wrong or double hit), for reproducing it.
struct DemCheckExample {
    RayClass ray_class = RayClass::nadir;
    std::string outcome;            ///< "miss", "false hit", "wrong hit", "double hit"
    std::array<float, 3> org{}, dir{};  ///< the ray as traced (t in (0, inf))
    bool our_hit = false;
    double our_t = 0;                   ///< our closest hit's t (if our_hit)
    std::array<double, 3> our_p{};      ///< its surface point
    std::size_t cell_i = 0, cell_j = 0;
    int triangle = 0;                   ///< our hit's cell and triangle (k)
    bool cgal_hit = false;
    double cgal_t = 0;                  ///< CGAL's first hit compared with (if cgal_hit)
    std::array<double, 3> cgal_p{};
};

/// Counts and error maxima of one ray class (or of all).
struct DemCheckCounts {
    std::size_t rays = 0;
    std::size_t cgal_hits = 0;            ///< rays with a CGAL hit (after the skipped ones; not in plane)
    std::size_t our_hits = 0;             ///< rays the HeightField hits
    std::size_t agree = 0;                ///< both miss, or both hit the same place (within tol)
    std::size_t hits_agree = 0;           ///< of agree: both hit
    std::size_t misses = 0;               ///< CGAL hits, we miss: leaks
    std::size_t false_hits = 0;           ///< we hit where CGAL has none, the ray farther than tol from its faces
    std::size_t marginal_false_hits = 0;  ///< the same within tol, before CGAL's hit or without one (tolerated)
    std::size_t wrong_hits = 0;           ///< both hit, CGAL's point farther than tol from our triangle
    std::size_t wrong_hits_behind = 0;    ///< of wrong_hits: ours beyond CGAL's first hit
    std::size_t double_hits = 0;          ///< re-launched rays that re-hit their first hit
    std::size_t in_plane = 0;             ///< CGAL's first intersection is a segment (not compared)
    std::size_t origin_near_plane = 0;    ///< rays with CGAL hits skipped: the origin within tol of their plane
    std::size_t touches = 0;              ///< rays with CGAL hits skipped: touches (no crossing)
    std::size_t rim = 0;                  ///< rays with CGAL hits skipped: within tol of the rim
    double max_height_error = 0;          ///< max |p.z - p_cgal.z| (agreeing and wrong hits)
    double max_point_error = 0;           ///< max |p - p_cgal| (agreeing and wrong hits)
    double max_t_rel_error = 0;           ///< max |t - t_cgal| / t_cgal (agreeing and wrong hits)
    double max_tol_fraction = 0;          ///< max distance(p_cgal, our triangle) / tol, agreeing hits
};

struct DemCheckReport {
    // the grid (the tested one)
    std::size_t samples_x = 0, samples_y = 0;
    std::size_t cells = 0, hole_cells = 0;
    // CGAL's triangulation of the reference grid
    std::size_t cgal_vertices = 0;          ///< non-nodata samples inserted
    std::size_t cgal_faces = 0;             ///< finite faces of the triangulation
    std::size_t cgal_surface_faces = 0;     ///< of those, in non-hole cells (2 per cell expected)
    std::size_t triangulation_mismatches = 0;  ///< non-hole cells whose faces are not (a,b,c), (a,c,d)
    bool constrained = true;                ///< options.constrain_diagonals
    // areas
    double our_area = 0;        ///< HeightField::area() of the tested grid
    double cgal_area = 0;       ///< sum of CGAL's surface faces' areas (reference grid)
    double area_rel_error = 0;  ///< (our_area - cgal_area) / cgal_area
    /// |area_rel_error| allowed: the bound on area()'s rounding, 16 (1 + a) u per triangle (a:
    /// the cells' aspect ratio, u = 2^-53) plus the double sum's (2 (nx - 1) + (ny - 1)) u (its
    /// longest chain of additions of positive terms), plus cgal_area_uncertainty.
    double area_tolerance = 0;
    double cgal_area_uncertainty = 0;  ///< relative bound on cgal_area's own error
    // rays
    std::size_t rays = 0;        ///< primary rays
    std::size_t relaunched = 0;  ///< re-launched rays (primary rays that hit)
    std::size_t exact_vertex_rays = 0;    ///< vertex/edge/diagonal rays verified to pass exactly through their vertex
    std::size_t exact_diagonal_rays = 0;  ///< diagonal rays whose xy line holds the diagonal exactly
    std::array<DemCheckCounts, kRayClassCount> classes{};  ///< by RayClass
    DemCheckCounts total;                                  ///< over every class, relaunch included
    std::vector<DemCheckExample> examples;                 ///< the first failing rays
    // time (wall-clock seconds)
    double seconds_triangulation = 0;  ///< CGAL triangulation, constraints, face classification
    double seconds_area = 0;
    double seconds_tree = 0;  ///< HeightField build and AABB tree
    double seconds_rays = 0;
    // verdict
    bool passed = false;
    std::string failure;  ///< one line, "" when passed: the first failed criterion
};

/// True when this build has the CGAL adapter (always, where this function links: it is defined
/// in libararat/src/cgal/dem_check.cpp; builds without it must not call anything here).
bool cgal_available();

/// Checks grid's HeightField against CGAL's triangulation of the same grid.
/// Throws GeometryError (core/error.hpp) with HeightField::invalid()'s message for a bad grid.
DemCheckReport check_dem(const DemGrid& grid, const DemCheckOptions& options = {});

/// The same check with the reference and the tested field apart: CGAL triangulates `reference`,
/// the rays are generated from `reference`, and `tested`'s HeightField is traced and its area
/// measured. check_dem(g, o) is check_dem(g, g, o). With tested != reference (a shifted corner,
/// perturbed heights, extra holes) the check must fail: the tests' negative control.
DemCheckReport check_dem(const DemGrid& reference, const DemGrid& tested, const DemCheckOptions& options);

/// The report as text for a terminal: grid, triangulation, areas, a table of the ray classes,
/// the error maxima, times and the verdict (`label`: what was checked, e.g. the file name).
std::string format_dem_check(const DemCheckReport& r, const std::string& label);

}  // namespace ararat::tools
