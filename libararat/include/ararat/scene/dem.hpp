#pragma once
/// \file
/// A `dem` object as a primitive of the traced scene (docs/terrain.md): where its raster lies
/// in the coordinates of the file (group) that holds it, its box there, the height field built
/// in a prototype's re-centred frame, and the periodic-tiling check of its edges.
///
/// **Placement** (place_dem). Start from the raster's own geotransform (GDAL's: the outer
/// corner of the first pixel and the signed pixel size; a raster without one, such as a legacy
/// HIPL image, has unit pixels with its south-west corner at (0, 0)), then
/// - `-extent ex ey`: the raster spans ex by ey (pixel size ex / cols, ey / rows, the signs of
///   the raster's kept), its south-west outer corner where it was;
/// - `-origin x y [z]`: its south-west outer corner moved to (x, y); z is added to every height;
/// - `-v s`: every height multiplied by s (before z is added).
/// Heights are sampled at pixel centres (height_field.hpp), so the surface spans the pixel
/// centres: half a pixel inside the raster's extent on every side.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "ararat/core/bbox.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/geometry/height_field.hpp"
#include "ararat/scene/scene_description.hpp"

namespace ararat {

/// A raster's grid in the coordinates of the file that holds its `dem` object.
struct DemPlacement {
    double x0 = 0, y0 = 0;   ///< outer corner of the first pixel
    double dx = 1, dy = -1;  ///< signed pixel size
    double vertical_scale = 1, z_offset = 0;  ///< z = z_offset + vertical_scale h
};

/// The placement rules of the file comment.
inline DemPlacement place_dem(const DemDesc& d, const DemRaster& r) {
    DemPlacement p;
    p.x0 = r.x0, p.y0 = r.y0, p.dx = r.dx, p.dy = r.dy;
    auto south_west = [&] {
        return Vec2d{std::min(p.x0, p.x0 + r.cols * p.dx), std::min(p.y0, p.y0 + r.rows * p.dy)};
    };
    auto move_south_west = [&](Vec2d to) {
        const Vec2d sw = south_west();
        p.x0 += to.x - sw.x;
        p.y0 += to.y - sw.y;
    };
    if (d.extent_x > 0 && d.extent_y > 0 && r.cols > 0 && r.rows > 0) {
        const Vec2d sw = south_west();
        p.dx = std::copysign(d.extent_x / r.cols, p.dx);
        p.dy = std::copysign(d.extent_y / r.rows, p.dy);
        p.x0 = p.dx > 0 ? sw.x : sw.x + d.extent_x;
        p.y0 = p.dy > 0 ? sw.y : sw.y + d.extent_y;
    }
    if (d.origin_given) move_south_west({d.origin.x, d.origin.y});
    p.vertical_scale = d.vertical_scale;
    p.z_offset = d.origin_given ? d.origin.z : 0.0;
    return p;
}

/// Box of the surface (pixel centres, heights of non-nodata samples) in the placement's frame.
inline Bbox3<double> dem_box(const DemPlacement& p, const DemRaster& r) {
    Bbox3<double> b;
    if (r.cols < 1 || r.rows < 1) return b;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const float h : r.heights)
        if (!std::isnan(h)) {
            const double z = p.z_offset + p.vertical_scale * double(h);
            lo = std::min(lo, z);
            hi = std::max(hi, z);
        }
    if (!(lo <= hi)) return b;
    const double xa = p.x0 + 0.5 * p.dx, xb = p.x0 + (r.cols - 0.5) * p.dx;
    const double ya = p.y0 + 0.5 * p.dy, yb = p.y0 + (r.rows - 0.5) * p.dy;
    b.extend(Vec3d{std::min(xa, xb), std::min(ya, yb), lo});
    b.extend(Vec3d{std::max(xa, xb), std::max(ya, yb), hi});
    return b;
}

/// Whether a height field can be placed by t without becoming an instance: a diagonal linear
/// part (axis-aligned scales, x and y of either sign) with a positive vertical scale.
inline bool dem_representable(const Transform& t) {
    const auto& m = t.m;
    for (int k : {1, 2, 3, 5, 6, 7})
        if (m[std::size_t(k)] != 0) return false;
    return m[0] != 0 && m[4] != 0 && m[8] > 0;
}

/// The height field of raster r placed by p and then by t (dem_representable(t)), in t's frame.
/// Coordinates are formed in double, so a UTM-sized corner re-centred by t stays exact.
/// Throws std::invalid_argument (height_field.hpp) for a grid it cannot hold.
inline std::shared_ptr<const HeightField> make_height_field(const DemRaster& r, const DemPlacement& p,
                                                            const Transform& t, std::uint32_t material) {
    const Vec3d c = t.apply_point(Vec3d{p.x0, p.y0, p.z_offset});
    return std::make_shared<const HeightField>(Vec2d{c.x, c.y}, t.m[0] * p.dx, t.m[4] * p.dy, std::size_t(r.cols),
                                               std::size_t(r.rows), r.heights, t.m[8] * p.vertical_scale,
                                               material, c.z);
}

/// Empty if the height field tiles periodically (its first and last columns hold the same
/// heights, and so do its first and last rows, nodata matching nodata), else where it does not.
inline std::string periodic_edge_mismatch(const HeightField& h) {
    const std::size_t nx = h.samples_x(), ny = h.samples_y();
    auto same = [](float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); };
    auto num = [](float v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.9g", double(v));
        return std::string(b);
    };
    auto at = [&](std::size_t i, std::size_t j) {
        return "sample (column " + std::to_string(i + 1) + ", row " + std::to_string(j + 1) + ")";
    };
    for (std::size_t j = 0; j < ny; ++j)
        if (!same(h.height(0, j), h.height(nx - 1, j)))
            return "its first and last columns differ at row " + std::to_string(j + 1) + " (" +
                   num(h.height(0, j)) + " vs " + num(h.height(nx - 1, j)) + " at " +
                   at(0, j) + " and " + at(nx - 1, j) + ")";
    for (std::size_t i = 0; i < nx; ++i)
        if (!same(h.height(i, 0), h.height(i, ny - 1)))
            return "its first and last rows differ at column " + std::to_string(i + 1) + " (" +
                   num(h.height(i, 0)) + " vs " + num(h.height(i, ny - 1)) + ")";
    return {};
}

}  // namespace ararat
