#pragma once
/// \file
/// The VTK tools (docs/tools.md): a parsed scene as VTK PolyData for ParaView (`ararat export`),
/// an offscreen picture of it (`ararat preview`), and reading such a file back. std types only;
/// implemented in ararat::vtk (src/vtk, VTK 9.1), which exists when the heavy adapters are built.
///
/// **Geometry.** Facets are triangles; the other primitives are tessellated with `segments`
/// points around (a disc: one polygon of `segments` vertices on its rim; a cylinder: `segments`
/// quads, plus two `segments`-gon caps for `ccyl`; spheres, ellipsoids and spheroids: a
/// latitude-longitude mesh of `segments` meridians and segments / 2 (at least 2) bands, triangles
/// at the poles and quads between); points are mapped through the group and clone transforms
/// exactly (an affine image of the tessellation). An infinite plane becomes the quad of the
/// plane over the xy bounds of the rest of the scene (a plane within 1e-9 of vertical is left
/// out, with a note); a `dem` object becomes its triangulated height field (two triangles per
/// cell whose four samples are not nodata, the a-c diagonal of geometry/height_field.hpp)
/// when load_dem is given, else it is left out with a note.
///
/// **Cell data** (every cell): `material` (Int32, index into the field-data string array
/// `material_names`, the scene's material table), `group` (Int32, index into `group_names`:
/// the group the primitive is written in; unnamed groups are "" and the root "(root)"),
/// `primitive` (Int32, index into `primitive_names`: triangle, disc, sphere, cylinder,
/// closed_cylinder, ellipsoid, spheroid, plane, dem), `prototype` (Int32: the clone target group
/// the cell was rendered through, -1 for none), `instance` (Int64: the clone instance, 0 for
/// none; nested clones: the innermost). Field data also holds `scene` (the file) and
/// `segments`.
///
/// **Instances.** expand (default): one .vtp with every clone instance's cells. keep: a .vtm
/// (vtkMultiBlockDataSet; the path must end in .vtm) whose blocks are `world` (what is rendered
/// outside clones, planes included), `instances` (a point per clone instance at its translation,
/// with point data `prototype` (Int32 group), `instance` (Int64) and `transform` (9 doubles: the
/// linear part as a VTK tensor, column-major, so ParaView's Tensor Glyph filter with eigenvalue
/// extraction and scaling off places the prototype block on each point), and one block per
/// prototype named `prototype <group>` (its own cells in its content frame; nested clones are
/// instances of their own, placed in the world; a prototype without cells of its own, a group
/// that holds only clones, has no block and its instances are not listed). VTK writes the
/// blocks into a folder named after the file.
///
/// **Writing** is atomic: a .vtp is written to a temporary file in the target's folder and
/// renamed; a .vtm and its folder are written in a temporary folder there and moved into place,
/// the folder first and the .vtm (the entry point) last.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ararat/io/scene_description.hpp"

namespace ararat::tools {

enum class VtkInstances { expand, keep };

struct VtkExportOptions {
    VtkInstances instances = VtkInstances::expand;
    int segments = 24;  ///< points around discs, cylinders, spheres (3 .. 1024)
    /// Reads a `dem` object's raster (io::read_dem_raster); without it DEMs are left out.
    std::function<DemRaster(const DemDesc&)> load_dem;
};

struct VtkExportSummary {
    std::uint64_t points = 0, cells = 0;  ///< in all blocks
    std::uint64_t instances = 0;          ///< clone instances rendered
    std::uint64_t listed_instances = 0;   ///< keep: points of the `instances` block
    std::uint64_t prototypes = 0;         ///< keep: prototype blocks
    std::vector<std::string> files;       ///< every file written (.vtm: its folder's files too)
    std::vector<std::string> notes;       ///< what was left out or approximated
};

/// Writes the scene to `path` (.vtp for expand, .vtm for keep). Throws ararat::Error (IoError
/// for files, Error for a bad option or geometry that cannot be meshed).
VtkExportSummary export_scene_vtk(const io::SceneDescription& scene, const std::string& path,
                                  const VtkExportOptions& options = {});

/// One dataset of a file read back with VTK's XML readers.
struct VtkBlockSummary {
    std::string name;  ///< block name (.vtm) or "" (.vtp)
    std::uint64_t points = 0, cells = 0;
    std::vector<std::string> cell_arrays, point_arrays, field_arrays;
    std::vector<std::int32_t> material, group, primitive, prototype;  ///< cell data, if present
    std::vector<std::int64_t> instance;                                ///< cell data, if present
    std::vector<std::uint64_t> cell_sizes;       ///< points per cell
    std::vector<std::int64_t> connectivity;      ///< the cells' point ids, cell after cell
    std::vector<std::string> material_names, group_names, primitive_names;  ///< field data
    std::array<double, 6> bounds{0, 0, 0, 0, 0, 0};  ///< xmin xmax ymin ymax zmin zmax
    double area = 0;  ///< total area of the polygonal cells (fan triangulation)
    // `instances` block (point data): per point its prototype group, instance and 9 numbers of
    // the linear part (column-major)
    std::vector<std::int32_t> instance_prototype;
    std::vector<std::int64_t> instance_id;
    std::vector<double> transforms;
    std::vector<double> point_coords;  ///< 3 per point
};

/// Reads a .vtp (vtkXMLPolyDataReader) or a .vtm (vtkXMLMultiBlockDataReader) back; throws
/// IoError if VTK cannot read it.
std::vector<VtkBlockSummary> read_vtk_summary(const std::string& path);

struct PreviewOptions {
    int width = 1024, height = 768;
    /// Camera direction as the job's view angles: the zenith and azimuth (clockwise from north,
    /// +y) of the camera's position seen from the scene.
    double view_zenith_deg = 55, view_azimuth_deg = 200;
    bool perspective = false;  ///< default: parallel projection
    bool legend = true;        ///< material colour legend
    int segments = 16;
    std::function<DemRaster(const DemDesc&)> load_dem;
};

struct PreviewSummary {
    std::uint64_t cells = 0;
    std::vector<std::string> materials;          ///< in legend order
    std::vector<std::array<double, 3>> colours;  ///< RGB in [0, 1] per material
    std::vector<std::string> notes;
};

/// Whether an offscreen OpenGL context can be made (VTK 9.1 in Debian renders through X: a
/// display is needed, e.g. Xvfb); `why` says what is missing when not.
bool preview_available(std::string* why = nullptr);

/// Renders the scene (materials coloured) to a PNG of width x height, written atomically.
/// Throws ararat::Error when no OpenGL context can be made (the message says why) or the
/// file cannot be written.
PreviewSummary render_scene_preview(const io::SceneDescription& scene, const std::string& png,
                                    const PreviewOptions& options = {});

}  // namespace ararat::tools
