#pragma once
/// \file
/// A faithful, std-typed description of a scene: what the scene reader (io/scene_reader.hpp)
/// produces from an extended-Wavefront scene and its material libraries (docs/scene-format.md),
/// what synthetic canopies (scene/synthetic.hpp) are generated into, and what
/// build_scene_geometry (scene/build_geometry.hpp) builds the traced scene from, before any
/// acceleration structure exists. Geometry is kept in double precision and in file coordinates;
/// the scene builder re-centres and converts it. Compact by design: a triangle is 3 vertex
/// indices + material + group (20 bytes), a disc 2 indices + radius + material + group.
///
/// The type belongs to scene/ (namespace ararat), not to io/, so that scene/ depends only on
/// the layers below it; io/scene_description.hpp gives the same types their io:: names.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "ararat/core/spectrum.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/core/type_list.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// Where a statement came from: index into SceneDescription::files and 1-based line.
struct SourceLoc {
    std::uint32_t file = 0;
    std::uint32_t line = 0;
};

/// Material and group indices on every primitive. material indexes SceneDescription::materials
/// (the names used by `usemtl`; built-ins WHITE and TRANSPARENT are entries like any other).
struct PrimTag {
    std::uint32_t material = 0;
    std::uint32_t group = 0;  ///< index into SceneDescription::groups (0 = the file's root)
};

struct TriangleDesc { std::uint32_t v[3]; PrimTag tag; };           ///< vertex indices (0-based)
struct DiscDesc { std::uint32_t centre, normal; double radius; PrimTag tag; };
struct SphereDesc { std::uint32_t centre; double radius; PrimTag tag; };
/// `cyl` (open) and `ccyl` (capped): base and top vertices.
struct CylinderDesc { std::uint32_t base, top; double radius; bool capped; PrimTag tag; };
/// `ell b ax ay az`: b is the lowest point; centre = b + (0, 0, az).
struct EllipsoidDesc { std::uint32_t base; Vec3d semi_axes; PrimTag tag; };
/// `spheroid b t r`: axis from base b to tip t, equatorial radius r.
struct SpheroidDesc { std::uint32_t base, tip; double radius; PrimTag tag; };
/// `plane n p`: normal-direction vertex n, point vertex p.
struct PlaneDesc { std::uint32_t normal, point; PrimTag tag; };
/// The heights of a DEM raster, as read (io::read_dem_raster; docs/terrain.md). The
/// geotransform is GDAL's, corner-based: pixel (col, row) covers [x0 + col dx, x0 + (col + 1) dx]
/// x [y0 + row dy, y0 + (row + 1) dy] (dy < 0 for a north-up raster), and its height is sampled
/// at the pixel centre. For pixel-is-point rasters GDAL has already shifted the transform by
/// half a pixel; it is never shifted again (area_or_point is only reported).
struct DemRaster {
    int cols = 0, rows = 0;
    double x0 = 0, y0 = 0;   ///< outer corner of the first pixel (geotransform[0], [3])
    double dx = 1, dy = -1;  ///< pixel size along x and y (geotransform[1], [5]; dy < 0 north-up)
    std::vector<float> heights;  ///< row-major, first row first; NaN = nodata (value or mask)
    std::string crs_wkt;         ///< the raster's coordinate reference system ("" if none)
    std::string area_or_point = "Area";  ///< GDAL's AREA_OR_POINT ("Area" or "Point")
    std::string driver;          ///< GDAL driver short name, or "HIPL"
    std::size_t nodata_cells = 0;
    bool georeferenced = false;  ///< false: no geotransform in the file (unit pixels assumed)

    float at(int col, int row) const { return heights[std::size_t(row) * std::size_t(cols) + std::size_t(col)]; }
    /// Centre of pixel (col, row) in the raster's coordinates.
    double centre_x(int col) const { return x0 + (col + 0.5) * dx; }
    double centre_y(int row) const { return y0 + (row + 0.5) * dy; }
};

/// `dem -filename FILE [-extent ex ey] [-origin x y [z]] [-v s] [-fill h]`: a raster height field. The
/// raster is read when the scene is built (io::read_dem_raster; placement: scene/dem.hpp).
struct DemDesc {
    std::string filename;  ///< resolved path
    double extent_x = 0, extent_y = 0;  ///< 0: not given
    Vec3d origin{0, 0, 0};
    bool origin_given = false;  ///< `-origin` was given
    double vertical_scale = 1.0;
    /// `-fill h`: nodata samples take the height h (raster units, before -v); NaN (the
    /// default): nodata cells are holes that rays pass through.
    double fill = std::numeric_limits<double>::quiet_NaN();
    /// A raster given in memory (a DEM made from an array, in Python): used instead of reading
    /// `filename`, which then only names it. Shared, immutable.
    std::shared_ptr<const DemRaster> raster;
    PrimTag tag;
    SourceLoc loc;
};

/// `load` with the rasters given in memory taken first (DemDesc::raster): what the tools that
/// take a raster loader (canopy structure, statistics, VTK) are handed by callers whose
/// scenes may hold in-memory DEMs. An empty `load` reads none from files.
inline std::function<DemRaster(const DemDesc&)> with_memory_rasters(std::function<DemRaster(const DemDesc&)> load) {
    return [load = std::move(load)](const DemDesc& dem) -> DemRaster {
        if (dem.raster) return *dem.raster;
        if (!load) throw std::runtime_error("no raster reader in this program (build with the GDAL adapter)");
        return load(dem);
    };
}


/// A `!{ ... !}` box. Group 0 is the implicit root of the top file.
struct GroupDesc {
    std::string name;                 ///< from `g NAME`; empty if unnamed
    bool is_definition = false;       ///< `#define`: rendered only through clones
    std::uint32_t parent = kNone;     ///< kNone for the root
    Transform transform;              ///< `transformation_matrix` statements, composed in order
    std::vector<std::uint32_t> children;  ///< sub-groups, in file order
    SourceLoc loc;                    ///< where `!{` was
};

/// `clone tx ty tz [Rx a] [Ry a] [Rz a] [Transform m..] [a] NAME`, resolved at parse time.
struct CloneDesc {
    std::uint32_t target = kNone;     ///< group index being instanced
    std::uint32_t group = 0;          ///< group in which the clone statement appears
    Transform transform;              ///< prototype -> enclosing group coordinates
    SourceLoc loc;
};

/// One material-library entry (docs/scene-format.md). Spectra are already read and tabulated.
struct MaterialDesc {
    enum class Kind { srm, transparent, mix, rpv, vpd, matmap, bump, reflectance_map };
    std::string name;
    Kind kind = Kind::srm;
    // srm: reflectance (and transmittance) over wavelength; a constant is a 1-point table.
    Tabulated reflectance, transmittance;
    double p_transmit = -1.0;  ///< P_T given in the matlib, or -1 (default tau/(rho+tau))
    // mix: earlier materials (indices into SceneDescription::materials) and weights.
    std::vector<std::uint32_t> components;
    std::vector<double> weights;
    // rpv: parameter spectra rho0, k, theta (HG asymmetry), rho_c.
    Tabulated rpv_rho0, rpv_k, rpv_theta, rpv_rhoc;
    // vpd: key=value pairs as written (checked by the reader); reflectance holds omega(lambda).
    std::vector<std::pair<std::string, std::string>> params;
    // matmap / bump: image file (resolved), DN -> material name lines, bump mode.
    std::string image;
    std::vector<std::pair<int, std::string>> dn_materials;
    std::string bump_mode;  ///< "u", "v" or "uv"
    double bump_height = std::numeric_limits<double>::quiet_NaN();  ///< bump: metres per image unit
                            ///< (NaN: not given); components[0] is the material under the map
    /// reflectance_map (`srmmap`): the wavelength (nm) of each image channel, ascending; empty:
    /// from the channel names, or one channel for every wavelength
    std::vector<double> map_wavelengths;
    bool defined = true;    ///< false for a name used by `usemtl` but not in any library
    bool ground = false;    ///< `ground NAME`: surfaces of this material are ground (tallies)
    SourceLoc loc;
};

/// The parsed scene. Indices in primitives are 0-based into `vertices`.
struct SceneDescription {
    std::vector<std::string> files;   ///< every file read (objects, includes, matlibs)
    std::vector<Vec3d> vertices;
    std::vector<GroupDesc> groups{GroupDesc{}};
    std::vector<CloneDesc> clones;
    std::vector<MaterialDesc> materials;
    std::vector<TriangleDesc> triangles;
    std::vector<DiscDesc> discs;
    std::vector<SphereDesc> spheres;
    std::vector<CylinderDesc> cylinders;
    std::vector<EllipsoidDesc> ellipsoids;
    std::vector<SpheroidDesc> spheroids;
    std::vector<PlaneDesc> planes;
    std::vector<DemDesc> dems;
    /// `!n idx nx ny nz` / `!local idx u v` per vertex (empty if the file has none; else one
    /// entry per vertex, NaN where not given).
    std::vector<Vec3d> vertex_normals;
    std::vector<Vec2d> vertex_uv;
    std::vector<std::string> warnings;  ///< "file:line: message" for ignored-but-harmless input

    std::string location(const SourceLoc& l) const {
        return (l.file < files.size() ? files[l.file] : std::string("?")) + ":" + std::to_string(l.line);
    }
};

/// The primitive lists of a SceneDescription, one per description type, in the order of the
/// statistics' counts. The builder (build_geometry.hpp), the statistics (io/scene_stats.hpp) and
/// `ararat info` iterate them; what each type does is its PrimitiveTraits
/// (scene/primitive_traits.hpp). A new primitive adds its list here (docs/architecture.md).
inline constexpr std::tuple kPrimitiveLists{
    &SceneDescription::triangles, &SceneDescription::discs,     &SceneDescription::spheres,
    &SceneDescription::cylinders, &SceneDescription::ellipsoids, &SceneDescription::spheroids,
    &SceneDescription::planes,    &SceneDescription::dems};

namespace detail {
template <class M>
struct primitive_list_element;
template <class D>
struct primitive_list_element<std::vector<D> SceneDescription::*> {
    using type = D;
};
template <class... M>
TypeList<typename primitive_list_element<M>::type...> primitive_list_types(const std::tuple<M...>&);
}  // namespace detail

/// The description types of kPrimitiveLists, in its order.
using PrimitiveDescs = decltype(detail::primitive_list_types(kPrimitiveLists));

/// The list of d that holds the primitives of description type D.
template <class D>
const std::vector<D>& primitives_of(const SceneDescription& d) {
    return d.*std::get<std::vector<D> SceneDescription::*>(kPrimitiveLists);
}
template <class D>
std::vector<D>& primitives_of(SceneDescription& d) {
    return d.*std::get<std::vector<D> SceneDescription::*>(kPrimitiveLists);
}

/// f(list) for every primitive list of d (a SceneDescription, const or not), in the order of
/// kPrimitiveLists.
template <class S, class F>
void for_each_primitive_list(S& d, F&& f) {
    std::apply([&](auto... list) { (f(d.*list), ...); }, kPrimitiveLists);
}

/// One flag per group: 1 if the group is rendered, i.e. reached from the root through sub-groups
/// that are not `#define` groups and through clones (a `#define` group is reached only through
/// a clone in a rendered group). Indices out of range are skipped (the builder reports them).
inline std::vector<char> rendered_groups(const SceneDescription& d) {
    const std::size_t ng = d.groups.size();
    std::vector<char> rendered(ng, 0);
    if (ng == 0) return rendered;
    std::vector<std::uint32_t> first(ng, kNone), next(d.clones.size(), kNone);  // clones by group
    for (std::uint32_t k = std::uint32_t(d.clones.size()); k-- > 0;)
        if (d.clones[k].group < ng) {
            next[k] = first[d.clones[k].group];
            first[d.clones[k].group] = k;
        }
    std::vector<std::uint32_t> work{0};
    rendered[0] = 1;
    auto reach = [&](std::uint32_t g) {
        if (g < ng && !rendered[g]) {
            rendered[g] = 1;
            work.push_back(g);
        }
    };
    while (!work.empty()) {
        const std::uint32_t g = work.back();
        work.pop_back();
        for (std::uint32_t c : d.groups[g].children)
            if (c < ng && !d.groups[c].is_definition) reach(c);
        for (std::uint32_t k = first[g]; k != kNone; k = next[k]) reach(d.clones[k].target);
    }
    return rendered;
}

/// `used` (one flag per material, e.g. the materials primitives name) closed over what a used
/// material stands for: mix components, a bump map's material, material-map entries (by name;
/// names no material has are left to the caller to report).
inline std::vector<char> reachable_materials(const SceneDescription& d, std::vector<char> used) {
    used.resize(d.materials.size(), 0);
    std::vector<std::uint32_t> work;
    for (std::uint32_t k = 0; k < used.size(); ++k)
        if (used[k]) work.push_back(k);
    auto reach = [&](std::uint32_t j) {
        if (j < used.size() && !used[j]) {
            used[j] = 1;
            work.push_back(j);
        }
    };
    while (!work.empty()) {
        const MaterialDesc& m = d.materials[work.back()];
        work.pop_back();
        for (std::uint32_t c : m.components) reach(c);
        for (const auto& e : m.dn_materials)
            for (std::uint32_t j = 0; j < d.materials.size(); ++j)
                if (d.materials[j].name == e.second) reach(j);
    }
    return used;
}

}  // namespace ararat
