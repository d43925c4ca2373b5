#pragma once
// The scene as a polygon mesh (std only): the tessellation of ararat/tools/scene_vtk.hpp,
// shared by the exporter and the preview of the VTK adapter.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/io/scene_description.hpp"
#include "ararat/tools/scene_walk.hpp"

namespace ararat::vtk_detail {

/// Primitive codes of the `primitive` cell array (and the names of `primitive_names`).
enum PrimCode : std::int32_t { kTri, kDisc, kSph, kCyl, kCcyl, kEll, kSpheroid, kPlane, kDem, kPrimCodes };
inline const char* const kPrimNames[kPrimCodes] = {"triangle",  "disc",      "sphere", "cylinder", "closed_cylinder",
                                                   "ellipsoid", "spheroid", "plane",  "dem"};

struct Tags {
    std::int32_t material = 0, group = 0, primitive = 0, prototype = -1;
    std::int64_t instance = 0;
};

struct Mesh {
    std::vector<double> xyz;                // 3 per point
    std::vector<std::int64_t> offsets{0};  // cell k: conn[offsets[k] .. offsets[k+1])
    std::vector<std::int64_t> conn;
    std::vector<std::int32_t> material, group, primitive, prototype;
    std::vector<std::int64_t> instance;
    Bbox3<double> box;

    std::size_t points() const { return xyz.size() / 3; }
    std::size_t cells() const { return offsets.size() - 1; }
    std::int64_t point(const Vec3d& p) {
        xyz.push_back(p.x);
        xyz.push_back(p.y);
        xyz.push_back(p.z);
        box.extend(p);
        return std::int64_t(points() - 1);
    }
    template <class It>
    void cell(It first, It last, const Tags& t) {
        conn.insert(conn.end(), first, last);
        offsets.push_back(std::int64_t(conn.size()));
        material.push_back(t.material);
        group.push_back(t.group);
        primitive.push_back(t.primitive);
        prototype.push_back(t.prototype);
        instance.push_back(t.instance);
    }
    void cell(std::initializer_list<std::int64_t> ids, const Tags& t) { cell(ids.begin(), ids.end(), t); }
};

/// Builds meshes of group trees (see scene_vtk.hpp for the tessellation).
class MeshBuilder {
public:
    MeshBuilder(const io::SceneDescription& d, const tools::GroupIndex& ix, int segments,
                std::function<DemRaster(const DemDesc&)> load_dem);

    /// Group g's own primitives, planes excepted, mapped by T, into m.
    void add_group(Mesh& m, std::uint32_t g, const Transform& T, std::int32_t prototype, std::int64_t instance);
    /// Group g's planes (mapped by T) are remembered for add_planes.
    void note_planes(std::uint32_t g, const Transform& T, std::int32_t prototype, std::int64_t instance);
    /// The remembered planes as quads over the xy bounds `xy` (or of m when xy is empty).
    void add_planes(Mesh& m, Bbox3<double> xy);

    const std::vector<std::string>& notes() const { return notes_; }
    void finish_notes();

private:
    const io::SceneDescription& d_;
    const tools::GroupIndex& ix_;
    int n_;  // segments
    std::function<DemRaster(const DemDesc&)> load_dem_;
    std::vector<DemRaster> rasters_;
    std::vector<char> raster_read_;
    std::vector<std::int64_t> vcache_;  // vertex -> point id within the current group visit
    std::vector<std::uint64_t> vstamp_;
    std::uint64_t visit_ = 0;
    std::vector<Vec3d> unit_sphere_;           // template points
    std::vector<std::vector<int>> sphere_cells_;
    struct PendingPlane {
        std::uint32_t plane;
        Transform T;
        Tags tags;
    };
    std::vector<PendingPlane> planes_;
    std::vector<std::string> notes_;
    std::uint64_t dems_skipped_ = 0, vertical_planes_ = 0;

    Vec3d vertex(std::uint32_t i) const;
    void sphere_like(Mesh& m, const Transform& A, const Tags& t);
};

}  // namespace ararat::vtk_detail
