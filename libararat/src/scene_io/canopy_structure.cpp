// Canopy structure of a parsed scene: LAI per material, the leaf-area-density profile and the
// leaf-angle histogram (see ararat/tools/canopy_structure.hpp).
#include "ararat/tools/canopy_structure.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "ararat/scene/dem.hpp"
#include "ararat/tools/scene_walk.hpp"

namespace ararat::tools {
namespace {

/// A facet or disc of a leaf material, as rendered: its area, the zenith angle of its normal
/// (folded into [0, 90] degrees) and the distribution of its area over height.
struct Leaf {
    enum Shape { kTriangle, kEllipse } shape;
    double area;
    double zenith_deg;
    // triangle: sorted vertex heights z0 <= z1 <= z2; ellipse: centre height z0 and half-range
    // z1 (the area of a uniform ellipse is spread over [z0 - z1, z0 + z1] with density
    // proportional to sqrt(1 - s^2), s = (z - z0) / z1)
    double z0, z1, z2;

    double lo() const { return shape == kTriangle ? z0 : z0 - z1; }
    double hi() const { return shape == kTriangle ? z2 : z0 + z1; }

    /// Fraction of the area at heights < h (strict) or <= h (!strict): they differ only for
    /// a horizontal leaf, whose whole area is at one height.
    double below(double h, bool strict) const {
        const double a = lo(), b = hi();
        if (h < a || (strict && h == a)) return 0.0;
        if (h > b || (!strict && h == b)) return 1.0;
        // here a < h < b, or a == h == b is impossible (handled above): a < b
        if (shape == kTriangle) {
            const double span = z2 - z0;
            if (h <= z1) return (h - z0) * (h - z0) / (span * (z1 - z0));
            return 1.0 - (z2 - h) * (z2 - h) / (span * (z2 - z1));
        }
        const double s = std::clamp((h - z0) / z1, -1.0, 1.0);
        return 0.5 + (s * std::sqrt(std::max(0.0, 1.0 - s * s)) + std::asin(s)) / kPi;
    }
};

double zenith_deg(const Vec3d& n) {
    return degrees(std::atan2(std::hypot(n.x, n.y), std::abs(n.z)));
}

std::string file0(const io::SceneDescription& d) { return d.files.empty() ? std::string() : d.files[0]; }

std::uint32_t material_by_name(const io::SceneDescription& d, const std::string& name, const char* option) {
    const std::uint32_t k = io::find_material(d, name);
    if (k == kNone)
        throw Error(file0(d), 0, std::string(option) + ": no material called '" + name + "' in the scene or its libraries");
    return k;
}

}  // namespace

CanopyStructure canopy_structure(const io::SceneDescription& d, const CanopyOptions& o) {
    if (o.angle_bins < 1 || o.angle_bins > 9000) throw Error("leaf-angle bins must be in [1, 9000], not " + std::to_string(o.angle_bins));
    if (o.layers < 1 || o.layers > 1000000) throw Error("profile layers must be in [1, 1000000], not " + std::to_string(o.layers));
    if (o.tile) {
        const auto& t = *o.tile;
        if (!(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]) && std::isfinite(t[3]) && t[2] > t[0] &&
              t[3] > t[1]))
            throw Error("tile: need x0 y0 x1 y1 with x1 > x0 and y1 > y0");
    }
    if (o.z_range && !(std::isfinite((*o.z_range)[0]) && std::isfinite((*o.z_range)[1]) && (*o.z_range)[1] > (*o.z_range)[0]))
        throw Error("z range: need lo hi with hi > lo");

    const std::size_t M = d.materials.size();
    std::vector<char> ground(M, 0), leaf(M, 0);
    for (std::size_t k = 0; k < M; ++k) ground[k] = d.materials[k].ground ? 1 : 0;
    for (const auto& n : o.ground_materials) ground[material_by_name(d, n, "ground")] = 1;
    if (o.leaf_materials.empty()) {
        for (std::size_t k = 0; k < M; ++k) leaf[k] = !ground[k];
    } else {
        for (const auto& n : o.leaf_materials) {
            const std::uint32_t k = material_by_name(d, n, "leaf");
            if (ground[k]) throw Error(file0(d), 0, "leaf: material '" + n + "' is ground (marked `ground` or named as ground)");
            leaf[k] = 1;
        }
    }

    const GroupIndex ix(d);
    std::vector<std::uint64_t> flat_n(M, 0), solid_n(M, 0), used(M, 0), terrain_n(M, 0);
    std::vector<double> flat_a(M, 0.0);
    std::vector<Leaf> leaves;
    Bbox3<double> box;  // finite primitives (solids: from the statistics below)
    std::uint64_t instances = 0, ground_prims = 0, planes = 0, dems = 0;
    bool dem_without_raster = false;
    // a DEM's box in its group's frame, from its raster (read once; the heights are not kept)
    std::vector<Bbox3<double>> dem_boxes(o.load_dem ? d.dems.size() : 0);
    std::vector<char> raster_read(dem_boxes.size(), 0);
    auto vertex = [&](std::uint32_t i) -> Vec3d {
        if (i >= d.vertices.size()) throw Error(file0(d), 0, "vertex index out of range");
        return d.vertices[i];
    };
    auto mat = [&](const PrimTag& t) -> std::uint32_t {
        if (t.material >= M) throw Error(file0(d), 0, "material index out of range");
        ++used[t.material];
        return t.material;
    };

    for_each_rendered_group(d, ix, [&](const GroupVisit& v) {
        instances = std::max(instances, v.instance);
        const Transform& T = v.to_world;
        ix.for_each(GroupIndex::kTriangle, v.group, [&](std::uint32_t i) {
            const TriangleDesc& t = d.triangles[i];
            const std::uint32_t m = mat(t.tag);
            const Vec3d p0 = T.apply_point(vertex(t.v[0])), p1 = T.apply_point(vertex(t.v[1])),
                        p2 = T.apply_point(vertex(t.v[2]));
            box.extend(p0).extend(p1).extend(p2);
            if (ground[m]) { ++ground_prims; return; }
            const Vec3d n = cross(p1 - p0, p2 - p0);
            const double a = 0.5 * length(n);
            ++flat_n[m];
            flat_a[m] += a;
            if (!leaf[m] || !(a > 0)) return;
            double z[3] = {p0.z, p1.z, p2.z};
            std::sort(z, z + 3);
            leaves.push_back({Leaf::kTriangle, a, zenith_deg(n), z[0], z[1], z[2]});
        });
        ix.for_each(GroupIndex::kDisc, v.group, [&](std::uint32_t i) {
            const DiscDesc& x = d.discs[i];
            const std::uint32_t m = mat(x.tag);
            const Vec3d nl = vertex(x.normal);
            if (!(length_squared(nl) > 0)) throw Error(file0(d), 0, "disc " + std::to_string(i + 1) + " has a zero normal");
            const Frame<double> f = Frame<double>::from_normal(normalize(nl));
            const Vec3d c = T.apply_point(vertex(x.centre));
            const Vec3d ea = T.apply_vector(f.s * x.radius), eb = T.apply_vector(f.t * x.radius);
            // exact box of the ellipse c + ea cos(phi) + eb sin(phi)
            const Vec3d half{std::hypot(ea.x, eb.x), std::hypot(ea.y, eb.y), std::hypot(ea.z, eb.z)};
            box.extend(c - half).extend(c + half);
            if (ground[m]) { ++ground_prims; return; }
            const Vec3d n = cross(ea, eb);
            const double a = kPi * length(n);
            ++flat_n[m];
            flat_a[m] += a;
            if (!leaf[m] || !(a > 0)) return;
            leaves.push_back({Leaf::kEllipse, a, zenith_deg(n), c.z, half.z, 0.0});
        });
        auto solids = [&](GroupIndex::Kind k, auto tag_of) {
            ix.for_each(k, v.group, [&](std::uint32_t i) {
                const std::uint32_t m = mat(tag_of(i));
                if (ground[m]) ++ground_prims;
                else ++solid_n[m];
            });
        };
        solids(GroupIndex::kSphere, [&](std::uint32_t i) { return d.spheres[i].tag; });
        solids(GroupIndex::kCylinder, [&](std::uint32_t i) { return d.cylinders[i].tag; });
        solids(GroupIndex::kEllipsoid, [&](std::uint32_t i) { return d.ellipsoids[i].tag; });
        solids(GroupIndex::kSpheroid, [&](std::uint32_t i) { return d.spheroids[i].tag; });
        ix.for_each(GroupIndex::kPlane, v.group, [&](std::uint32_t i) {
            ++terrain_n[mat(d.planes[i].tag)];
            ++planes;
            ++ground_prims;
        });
        ix.for_each(GroupIndex::kDem, v.group, [&](std::uint32_t i) {
            const DemDesc& q = d.dems[i];
            ++terrain_n[mat(q.tag)];
            ++dems;
            ++ground_prims;
            if (o.load_dem) {
                if (!raster_read[i]) {
                    try {
                        const DemRaster r = o.load_dem(q);
                        dem_boxes[i] = dem_box(place_dem(q, r), r);
                    } catch (const Error&) {
                        throw;
                    } catch (const std::exception& e) {
                        throw IoError(q.filename, 0, e.what());
                    }
                    raster_read[i] = 1;
                }
                box.extend(T.apply_box(dem_boxes[i]));
            } else {  // as io::compute_scene_stats: the -origin / -extent rectangle
                dem_without_raster = true;
                box.extend(T.apply_point(q.origin));
                box.extend(T.apply_point(q.origin + Vec3d{q.extent_x, q.extent_y, 0}));
            }
        });
    });

    // Solids: their areas (exact under any affine map) and bounds from the scene statistics,
    // computed on a copy of the scene that holds only them.
    std::vector<double> solid_a(M, 0.0);
    std::vector<std::string> solid_notes;
    if (!d.spheres.empty() || !d.cylinders.empty() || !d.ellipsoids.empty() || !d.spheroids.empty()) {
        io::SceneDescription s;
        s.files = d.files;
        s.vertices = d.vertices;
        s.groups = d.groups;
        s.clones = d.clones;
        s.materials = d.materials;
        s.spheres = d.spheres;
        s.cylinders = d.cylinders;
        s.ellipsoids = d.ellipsoids;
        s.spheroids = d.spheroids;
        const io::SceneStats st = io::compute_scene_stats(s);
        if (!st.bounds.empty()) box.extend(st.bounds);
        for (const auto& ms : st.materials) {
            const std::uint32_t k = io::find_material(d, ms.name);
            if (k == kNone) continue;
            if (!ground[k]) solid_a[k] = ms.area;
        }
        for (const auto& n : st.notes) solid_notes.push_back("solid areas: " + n);
    }

    CanopyStructure r;
    r.instances = instances;
    r.ground_primitives = ground_prims;
    r.tile_given = bool(o.tile);
    if (o.tile) {
        r.ground_rect = *o.tile;
    } else {
        if (box.empty())
            throw Error(file0(d), 0, "no ground area: the scene has no finite primitive to take its xy footprint from (give a tile)");
        r.ground_rect = {box.lo.x, box.lo.y, box.hi.x, box.hi.y};
    }
    r.ground_area = (r.ground_rect[2] - r.ground_rect[0]) * (r.ground_rect[3] - r.ground_rect[1]);
    if (!(r.ground_area > 0))
        throw Error(file0(d), 0, "no ground area: the scene's xy footprint is " + std::to_string(r.ground_rect[2] - r.ground_rect[0]) +
                                     " x " + std::to_string(r.ground_rect[3] - r.ground_rect[1]) + " (give a tile)");

    for (std::uint32_t k = 0; k < M; ++k) {
        if (!used[k]) continue;
        MaterialCanopy m;
        m.name = d.materials[k].name;
        m.index = k;
        // a material only planes and DEMs use is ground too (those are always ground)
        m.ground = ground[k] || terrain_n[k] == used[k];
        m.leaf = leaf[k] && !m.ground;
        m.flat_primitives = flat_n[k];
        m.solid_primitives = solid_n[k];
        m.flat_area = flat_a[k];
        m.solid_area = solid_a[k];
        m.leaf_area = m.ground ? 0.0 : m.flat_area + 0.5 * m.solid_area;
        m.lai = m.leaf_area / r.ground_area;
        if (m.leaf) r.leaf_area += m.leaf_area;
        r.materials.push_back(std::move(m));
    }
    r.lai = r.leaf_area / r.ground_area;

    // Profile and histogram over the facets and discs of the leaf materials.
    r.leaves = leaves.size();
    double zl = kInf<double>, zh = -kInf<double>;
    for (const Leaf& l : leaves) {
        zl = std::min(zl, l.lo());
        zh = std::max(zh, l.hi());
    }
    if (o.z_range) {
        zl = (*o.z_range)[0];
        zh = (*o.z_range)[1];
    } else if (leaves.empty()) {
        zl = 0, zh = 1;
    } else if (!(zh > zl)) {
        zl -= 0.5, zh += 0.5;
        r.notes.push_back("all leaves are at one height: the profile spans it +- 0.5");
    }
    const int L = o.layers, B = o.angle_bins;
    r.z_lo = zl, r.z_hi = zh, r.dz = (zh - zl) / L;
    std::vector<double> layer_area(std::size_t(L), 0.0);
    r.angle_area.assign(std::size_t(B), 0.0);
    double leaf_flat = 0, angle_sum = 0;
    std::vector<double> edges(std::size_t(L) + 1);
    for (int k = 0; k <= L; ++k) edges[std::size_t(k)] = k == L ? zh : zl + k * r.dz;
    for (const Leaf& l : leaves) {
        leaf_flat += l.area;
        angle_sum += l.area * l.zenith_deg;
        const int b = std::min(B - 1, int(l.zenith_deg / (90.0 / B)));
        r.angle_area[std::size_t(std::max(0, b))] += l.area;
        // layers the leaf overlaps: [first, last]
        const double lo = l.lo(), hi = l.hi();
        r.area_below += l.area * l.below(zl, true);
        r.area_above += l.area * (1.0 - l.below(zh, false));
        if (hi < zl || lo > zh) continue;
        // one layer more on each side: the edges are zl + k dz, rounded apart from the division
        const int first = std::clamp(int(std::floor((lo - zl) / r.dz)) - 1, 0, L - 1);
        const int last = std::clamp(int(std::floor((hi - zl) / r.dz)) + 1, 0, L - 1);
        double prev = l.below(edges[std::size_t(first)], true);
        for (int k = first; k <= last; ++k) {
            const double next = k == L - 1 ? l.below(zh, false) : l.below(edges[std::size_t(k) + 1], true);
            layer_area[std::size_t(k)] += l.area * (next - prev);
            prev = next;
        }
    }
    r.lad.resize(std::size_t(L));
    for (int k = 0; k < L; ++k) r.lad[std::size_t(k)] = layer_area[std::size_t(k)] / (r.ground_area * r.dz);
    r.profile_lai = leaf_flat / r.ground_area;
    r.angle_fraction.assign(std::size_t(B), 0.0);
    if (leaf_flat > 0) {
        for (int b = 0; b < B; ++b) r.angle_fraction[std::size_t(b)] = r.angle_area[std::size_t(b)] / leaf_flat;
        r.mean_leaf_angle_deg = angle_sum / leaf_flat;
    }

    // Notes.
    std::uint64_t leaf_solids = 0;
    for (std::size_t k = 0; k < M; ++k) leaf_solids += leaf[k] ? solid_n[k] : 0;
    if (leaf_solids)
        r.notes.push_back(std::to_string(leaf_solids) +
                          " spheres, cylinders, ellipsoids or spheroids of leaf materials count at half their surface "
                          "area in the LAI and are not in the profile or the angle histogram");
    r.notes.insert(r.notes.end(), solid_notes.begin(), solid_notes.end());
    if (planes) r.notes.push_back(std::to_string(planes) + " infinite plane(s) left out as ground");
    if (dems) r.notes.push_back(std::to_string(dems) + " dem object(s) left out as ground");
    if (dem_without_raster && !o.tile)
        r.notes.push_back("dem rasters were not read: their footprint is their -origin/-extent rectangle");
    if (r.area_below > 0 || r.area_above > 0) {
        std::ostringstream s;
        s << "leaf area outside the profile's heights: " << r.area_below << " below, " << r.area_above << " above";
        r.notes.push_back(s.str());
    }
    return r;
}

}  // namespace ararat::tools
