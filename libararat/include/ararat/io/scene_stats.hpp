#pragma once
/// \file
/// Summary statistics of a SceneDescription (what `ararat info` prints): primitive counts as
/// stored and as rendered (through clones), world bounds, one-sided areas by material, memory.
/// std types only; implemented in ararat::scene_io.
///
/// "Rendered" follows the scene semantics of scene_reader.hpp: a group marked `#define` (and
/// everything below it) is rendered only through clones; a clone renders its target group with
/// the target's own transform, placed by the clone transform in the clone's group; the root
/// group's transform applies to everything. Areas and bounds are exact under any affine
/// transform: triangles by transforming their vertices; discs and cylinder caps by the area
/// factor |M u x M v|; spheres, ellipsoids and spheroids as the image ellipsoid (semi-axes from
/// the singular values) with the surface area 4 pi abc R_G(a^-2, b^-2, c^-2) (Carlson's
/// symmetric elliptic integral, computed by duplication to ~1e-15); open cylinder walls under a
/// non-similarity transform by a periodic trapezoid rule (spectrally accurate). A DEM whose
/// raster SceneStatsOptions::load_dem reads counts as its triangulated surface (sum of its
/// triangles' areas, in double; bounds: its box, scene/dem.hpp's dem_box, transformed);
/// without a reader it has no area and contributes its (origin, extent) rectangle at the origin
/// height. Planes (infinite) have no area and are left out of the bounds.
///
/// Every primitive type is measured and counted through its traits (scene/primitive_traits.hpp,
/// used by the implementation): nothing here names one.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/io/scene_description.hpp"

namespace ararat::io {

/// One kind of primitive count: its JSON key ("triangles", "closed_cylinders", ...) and its
/// label in `ararat info`'s table ("triangles", "closed cylinders", ...).
struct CountKind {
    const char* key;
    const char* label;
};

/// Every kind of count, in table order: triangles, discs, spheres, cylinders, closed cylinders
/// (a `ccyl` is counted apart from an open `cyl`), ellipsoids, spheroids, planes, dems.
const std::vector<CountKind>& count_kinds();

/// Counts per kind of count_kinds().
struct PrimitiveCounts {
    std::vector<std::uint64_t> n = std::vector<std::uint64_t>(count_kinds().size(), 0);
    /// The count of the kind with JSON key `key`; throws std::out_of_range for an unknown key.
    std::uint64_t operator[](std::string_view key) const;
    std::uint64_t total() const {
        std::uint64_t t = 0;
        for (const std::uint64_t c : n) t += c;
        return t;
    }
};

struct MaterialStats {
    std::string name;
    std::string kind;  ///< "srm", "transparent", "mix", "rpv", "vpd", "matmap", "bump"
    bool defined = true;
    std::uint64_t primitives = 0;  ///< rendered primitives using it
    double area = 0.0;             ///< their one-sided area, world units^2
};

struct SceneStats {
    std::size_t files = 0, vertices = 0, groups = 0, definition_groups = 0, clones = 0;
    PrimitiveCounts stored;              ///< as written in the files
    PrimitiveCounts rendered;            ///< through groups and clones, definitions only via clones
    std::uint64_t instanced_clones = 0;  ///< clone instances rendered (nested clones multiply)
    Bbox3<double> bounds;     ///< world bounds of the rendered primitives (planes excluded)
    bool unbounded = false;   ///< a rendered plane extends to infinity
    double total_area = 0.0;  ///< sum of MaterialStats::area
    std::vector<MaterialStats> materials;  ///< the materials rendered primitives use, file order
    std::size_t memory_bytes = 0;          ///< description_memory_bytes()
    std::vector<std::string> notes;        ///< caveats (DEM areas unknown, approximations...)
};

struct SceneStatsOptions {
    /// Rendering is traversed instance by instance (exact) while the rendered primitive count is
    /// below this; above it, per-group results are reused (bounds then conservative boxes of
    /// boxes, areas scaled by |det M|^(2/3) under clones that are not similarities; a note says so).
    std::uint64_t exact_budget = 20'000'000;
    /// Reads the raster of a `dem` object (io::read_dem_raster), for the DEM's true bounds and
    /// area; its exceptions propagate. Without it, see the file comment.
    std::function<DemRaster(const DemDesc&)> load_dem;
};

/// Computes the statistics (SceneStatsOptions says how).
SceneStats compute_scene_stats(const SceneDescription& scene, const SceneStatsOptions& options);
/// The same without a raster reader.
SceneStats compute_scene_stats(const SceneDescription& scene,
                               std::uint64_t exact_budget = 20'000'000);

/// Heap + inline bytes held by the description (vector capacities, strings, tables).
std::size_t description_memory_bytes(const SceneDescription& scene);

/// Surface area of the ellipsoid with semi-axes a, b, c > 0: 4 pi abc R_G(a^-2, b^-2, c^-2).
double ellipsoid_area(double a, double b, double c);

/// Name of a material kind ("srm", ...).
const char* material_kind_name(MaterialDesc::Kind k);

}  // namespace ararat::io
