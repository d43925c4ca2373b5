#pragma once
/// \file
/// The structure of a vegetation canopy in a parsed scene (what `ararat lai` prints;
/// docs/tools.md): leaf area index per material, the leaf-area-density profile over height and
/// the leaf-angle histogram. std types only; implemented in ararat::scene_io
/// (src/scene_io/canopy_structure.cpp), so that a binding can call it.
///
/// Definitions:
/// - **Ground** surfaces are left out: infinite planes, `dem` objects, and every primitive whose
///   material is marked `ground` in the material library (or named in
///   CanopyOptions::ground_materials).
/// - **Leaf area** of a material: the one-sided area of its facets and discs plus half the
///   surface area of its spheres, cylinders, ellipsoids and spheroids (the hemi-surface
///   convention for non-flat elements, Chen & Black 1992, which is the one-sided area in the
///   limit of a flat element), through groups and clones as rendered (areas exact under any
///   affine transform: a disc becomes an ellipse). Solid areas are io::compute_scene_stats'.
/// - **Ground area**: the xy footprint of the rendered scene's bounds (every finite primitive,
///   ground included; `dem` objects by their rasters when CanopyOptions::load_dem is given,
///   else by their `-origin`/`-extent` rectangle as in io::compute_scene_stats), or the
///   rectangle CanopyOptions::tile (periodic scenes: the tile, not the overhanging leaves).
/// - **LAI** = leaf area / ground area, per material and in total over the leaf materials
///   (CanopyOptions::leaf_materials, default every material that is not ground).
/// - **Leaf-area-density profile**: the leaf area (of facets and discs of the leaf materials)
///   between two heights per unit ground area and height, m^2/m^3, in `layers` equal layers
///   over z_range (default the leaves' z extent). Each facet and disc is split between layers
///   exactly (the area of a triangle or ellipse below a height is known in closed form), so
///   sum(lad) * dz equals the facets' and discs' LAI to rounding. Solids are not in it.
/// - **Leaf-angle histogram**: the area-weighted distribution of the leaf normal's zenith
///   angle, folded into [0, 90] degrees (leaves are two-sided), in `angle_bins` equal bins, of
///   the facets and discs of the leaf materials; solids (whose normals cover all directions)
///   are not in it. `fraction` sums to 1 (when there is leaf area); compare with the
///   integral of g(theta) over each bin, e.g. cos(lo) - cos(hi) for a spherical distribution.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ararat/io/scene_description.hpp"

namespace ararat::tools {

struct CanopyOptions {
    /// Ground rectangle {x0, y0, x1, y1} (x1 > x0, y1 > y0); none: the scene's xy footprint.
    std::optional<std::array<double, 4>> tile;
    /// Material names counted as ground besides those marked `ground` (each must exist).
    std::vector<std::string> ground_materials;
    /// Material names whose area is leaf area (each must exist and not be ground); empty:
    /// every material that is not ground.
    std::vector<std::string> leaf_materials;
    int angle_bins = 18;  ///< leaf-angle histogram bins over [0, 90] degrees (>= 1)
    int layers = 20;      ///< LAD profile layers (>= 1)
    /// Heights {lo, hi} (hi > lo) of the profile; none: the leaves' z extent (padded by 0.5 on
    /// each side when all leaves are at one height).
    std::optional<std::array<double, 2>> z_range;
    /// Reads a `dem` object's raster (io::read_dem_raster), for the footprint; optional.
    std::function<DemRaster(const DemDesc&)> load_dem;
};

struct MaterialCanopy {
    std::string name;
    std::uint32_t index = 0;   ///< into SceneDescription::materials
    bool ground = false;       ///< left out as ground (marked, named, or used only by planes and DEMs)
    bool leaf = false;         ///< counted in the total LAI and the profiles
    std::uint64_t flat_primitives = 0;   ///< rendered facets and discs
    std::uint64_t solid_primitives = 0;  ///< rendered spheres, cylinders, ellipsoids, spheroids
    double flat_area = 0;   ///< one-sided area of the facets and discs
    double solid_area = 0;  ///< total surface area of the solids
    double leaf_area = 0;   ///< flat_area + solid_area / 2 (0 for ground)
    double lai = 0;         ///< leaf_area / ground_area
};

struct CanopyStructure {
    std::array<double, 4> ground_rect{0, 0, 0, 0};  ///< {x0, y0, x1, y1}
    bool tile_given = false;
    double ground_area = 0;      ///< m^2 of the ground rectangle
    double leaf_area = 0;        ///< sum of leaf_area over the leaf materials
    double lai = 0;              ///< leaf_area / ground_area
    std::vector<MaterialCanopy> materials;  ///< materials rendered primitives use, by index
    std::uint64_t instances = 0;            ///< clone instances rendered
    std::uint64_t leaves = 0;               ///< facets and discs in the profiles
    std::uint64_t ground_primitives = 0;    ///< rendered primitives left out as ground (planes,
                                            ///< dems and ground-material primitives)
    // Leaf-area-density profile (facets and discs of the leaf materials).
    double z_lo = 0, z_hi = 0, dz = 0;
    std::vector<double> lad;           ///< m^2/m^3 per layer, bottom first
    double area_below = 0, area_above = 0;  ///< leaf area outside [z_lo, z_hi], m^2
    double profile_lai = 0;            ///< the facets' and discs' leaf area / ground area
    // Leaf-angle histogram (facets and discs of the leaf materials).
    std::vector<double> angle_area;      ///< m^2 per bin, bin k covers [k, k+1] * 90 / bins degrees
    std::vector<double> angle_fraction;  ///< angle_area / its sum
    double mean_leaf_angle_deg = 0;      ///< area-weighted mean zenith angle of the leaf normals
    std::vector<std::string> notes;      ///< caveats (solids not in the profiles, ...)
};

/// Computes the canopy structure. Throws ararat::Error for an unknown or contradictory material
/// name, a bad option (bins, layers, tile, z_range) or an empty ground area (no finite
/// primitive and no tile).
CanopyStructure canopy_structure(const io::SceneDescription& scene, const CanopyOptions& options = {});

}  // namespace ararat::tools
