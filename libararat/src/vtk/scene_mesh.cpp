// The scene as a polygon mesh (see scene_mesh.hpp and ararat/tools/scene_vtk.hpp).
#include "scene_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "ararat/core/error.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/math.hpp"
#include "ararat/scene/dem.hpp"

namespace ararat::vtk_detail {
namespace {

/// The transform of the unit frame (s, t, n) scaled by (a, b, c) about centre c0.
Transform frame_map(const Frame<double>& f, Vec3d scale, Vec3d centre) {
    Transform A;
    A.m = {f.s.x * scale.x, f.t.x * scale.y, f.n.x * scale.z, f.s.y * scale.x, f.t.y * scale.y,
           f.n.y * scale.z, f.s.z * scale.x, f.t.z * scale.y, f.n.z * scale.z};
    A.t = centre;
    return A;
}

std::string where(const io::SceneDescription& d, std::uint32_t g) {
    return g < d.groups.size() ? d.location(d.groups[g].loc) : std::string("?");
}

}  // namespace

MeshBuilder::MeshBuilder(const io::SceneDescription& d, const tools::GroupIndex& ix, int segments,
                         std::function<DemRaster(const DemDesc&)> load_dem)
    : d_(d), ix_(ix), n_(segments), load_dem_(std::move(load_dem)) {
    if (segments < 3 || segments > 1024) throw Error("segments must be in [3, 1024], not " + std::to_string(segments));
    rasters_.resize(d.dems.size());
    raster_read_.assign(d.dems.size(), 0);
    vcache_.assign(d.vertices.size(), 0);
    vstamp_.assign(d.vertices.size(), 0);
    // unit sphere: north pole, rings 1 .. R-1, south pole; R = max(2, n / 2) bands
    const int R = std::max(2, n_ / 2);
    unit_sphere_.push_back({0, 0, 1});
    for (int i = 1; i < R; ++i) {
        const double th = kPi * i / R;
        for (int j = 0; j < n_; ++j) {
            const double ph = 2 * kPi * j / n_;
            unit_sphere_.push_back({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
        }
    }
    unit_sphere_.push_back({0, 0, -1});
    const int south = int(unit_sphere_.size()) - 1;
    auto ring = [&](int i, int j) { return 1 + (i - 1) * n_ + (j % n_); };
    for (int j = 0; j < n_; ++j) sphere_cells_.push_back({0, ring(1, j), ring(1, j + 1)});
    for (int i = 1; i + 1 < R; ++i)
        for (int j = 0; j < n_; ++j) sphere_cells_.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)});
    for (int j = 0; j < n_; ++j) sphere_cells_.push_back({ring(R - 1, j), south, ring(R - 1, j + 1)});
}

Vec3d MeshBuilder::vertex(std::uint32_t i) const {
    if (i >= d_.vertices.size()) throw Error(d_.files.empty() ? std::string() : d_.files[0], 0, "vertex index out of range");
    return d_.vertices[i];
}

void MeshBuilder::sphere_like(Mesh& m, const Transform& A, const Tags& t) {
    const std::int64_t base = std::int64_t(m.points());
    for (const Vec3d& u : unit_sphere_) m.point(A.apply_point(u));
    std::vector<std::int64_t> ids;
    for (const auto& c : sphere_cells_) {
        ids.clear();
        for (int k : c) ids.push_back(base + k);
        m.cell(ids.begin(), ids.end(), t);
    }
}

void MeshBuilder::add_group(Mesh& m, std::uint32_t g, const Transform& T, std::int32_t prototype, std::int64_t instance) {
    ++visit_;
    Tags t;
    t.group = std::int32_t(g);
    t.prototype = prototype;
    t.instance = instance;
    auto mat = [&](const PrimTag& tag) { return std::int32_t(tag.material); };
    // facets: vertices shared within the group visit
    t.primitive = kTri;
    ix_.for_each(tools::GroupIndex::kTriangle, g, [&](std::uint32_t i) {
        const TriangleDesc& tr = d_.triangles[i];
        std::int64_t id[3];
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = tr.v[k];
            (void)vertex(v);
            if (vstamp_[v] != visit_) {
                vstamp_[v] = visit_;
                vcache_[v] = m.point(T.apply_point(d_.vertices[v]));
            }
            id[k] = vcache_[v];
        }
        t.material = mat(tr.tag);
        m.cell({id[0], id[1], id[2]}, t);
    });
    std::vector<std::int64_t> ids;
    t.primitive = kDisc;
    ix_.for_each(tools::GroupIndex::kDisc, g, [&](std::uint32_t i) {
        const DiscDesc& x = d_.discs[i];
        const Vec3d nl = vertex(x.normal);
        if (!(length_squared(nl) > 0)) throw Error(where(d_, g), 0, "disc " + std::to_string(i + 1) + " has a zero normal");
        const Transform A = T * frame_map(Frame<double>::from_normal(normalize(nl)), Vec3d(x.radius), vertex(x.centre));
        ids.clear();
        for (int j = 0; j < n_; ++j) {
            const double ph = 2 * kPi * j / n_;
            ids.push_back(m.point(A.apply_point({std::cos(ph), std::sin(ph), 0})));
        }
        t.material = mat(x.tag);
        m.cell(ids.begin(), ids.end(), t);
    });
    t.primitive = kSph;
    ix_.for_each(tools::GroupIndex::kSphere, g, [&](std::uint32_t i) {
        const SphereDesc& x = d_.spheres[i];
        t.material = mat(x.tag);
        sphere_like(m, T * frame_map(Frame<double>{}, Vec3d(x.radius), vertex(x.centre)), t);
    });
    ix_.for_each(tools::GroupIndex::kCylinder, g, [&](std::uint32_t i) {
        const CylinderDesc& x = d_.cylinders[i];
        const Vec3d b = vertex(x.base), e = vertex(x.top), axis = e - b;
        const double h = length(axis);
        if (!(h > 0)) throw Error(where(d_, g), 0, "cylinder " + std::to_string(i + 1) + " has a zero-length axis");
        const Transform A = T * frame_map(Frame<double>::from_normal(axis / h), {x.radius, x.radius, h}, b);
        const std::int64_t base = std::int64_t(m.points());
        for (int z = 0; z < 2; ++z)
            for (int j = 0; j < n_; ++j) {
                const double ph = 2 * kPi * j / n_;
                m.point(A.apply_point({std::cos(ph), std::sin(ph), double(z)}));
            }
        t.material = mat(x.tag);
        t.primitive = x.capped ? kCcyl : kCyl;
        for (int j = 0; j < n_; ++j) {
            const std::int64_t a0 = base + j, a1 = base + (j + 1) % n_;
            m.cell({a0, a1, a1 + n_, a0 + n_}, t);
        }
        if (x.capped) {
            ids.clear();
            for (int j = n_; j-- > 0;) ids.push_back(base + j);  // bottom, facing -axis
            m.cell(ids.begin(), ids.end(), t);
            ids.clear();
            for (int j = 0; j < n_; ++j) ids.push_back(base + n_ + j);
            m.cell(ids.begin(), ids.end(), t);
        }
    });
    t.primitive = kEll;
    ix_.for_each(tools::GroupIndex::kEllipsoid, g, [&](std::uint32_t i) {
        const EllipsoidDesc& x = d_.ellipsoids[i];
        t.material = mat(x.tag);
        const Vec3d c = vertex(x.base) + Vec3d(0, 0, x.semi_axes.z);
        sphere_like(m, T * frame_map(Frame<double>{}, abs(x.semi_axes), c), t);
    });
    t.primitive = kSpheroid;
    ix_.for_each(tools::GroupIndex::kSpheroid, g, [&](std::uint32_t i) {
        const SpheroidDesc& x = d_.spheroids[i];
        const Vec3d b = vertex(x.base), e = vertex(x.tip), axis = e - b;
        const double h = 0.5 * length(axis);
        if (!(h > 0)) throw Error(where(d_, g), 0, "spheroid " + std::to_string(i + 1) + " has a zero-length axis");
        t.material = mat(x.tag);
        sphere_like(m, T * frame_map(Frame<double>::from_normal(axis / (2 * h)), {x.radius, x.radius, h}, (b + e) * 0.5), t);
    });
    t.primitive = kDem;
    ix_.for_each(tools::GroupIndex::kDem, g, [&](std::uint32_t i) {
        const DemDesc& q = d_.dems[i];
        if (!load_dem_) {
            ++dems_skipped_;
            return;
        }
        if (!raster_read_[i]) {
            try {
                rasters_[i] = load_dem_(q);
            } catch (const Error&) {
                throw;
            } catch (const std::exception& e) {
                throw IoError(q.filename, 0, e.what());
            }
            if (!std::isnan(q.fill))
                for (float& hgt : rasters_[i].heights)
                    if (std::isnan(hgt)) hgt = float(q.fill);
            raster_read_[i] = 1;
        }
        const DemRaster& r = rasters_[i];
        const DemPlacement p = place_dem(q, r);
        const std::size_t nx = std::size_t(std::max(0, r.cols)), ny = std::size_t(std::max(0, r.rows));
        std::vector<std::int64_t> pid(nx * ny, -1);
        for (std::size_t j = 0; j < ny; ++j)
            for (std::size_t k = 0; k < nx; ++k) {
                const float hgt = r.at(int(k), int(j));
                if (std::isnan(hgt)) continue;
                pid[j * nx + k] = m.point(T.apply_point({p.x0 + (double(k) + 0.5) * p.dx, p.y0 + (double(j) + 0.5) * p.dy,
                                                         p.z_offset + p.vertical_scale * double(hgt)}));
            }
        t.material = mat(q.tag);
        for (std::size_t j = 0; j + 1 < ny; ++j)
            for (std::size_t k = 0; k + 1 < nx; ++k) {
                const std::int64_t a = pid[j * nx + k], b = pid[j * nx + k + 1], c = pid[(j + 1) * nx + k + 1],
                                   dd = pid[(j + 1) * nx + k];
                if (a < 0 || b < 0 || c < 0 || dd < 0) continue;
                m.cell({a, b, c}, t);
                m.cell({a, c, dd}, t);
            }
    });
}

void MeshBuilder::note_planes(std::uint32_t g, const Transform& T, std::int32_t prototype, std::int64_t instance) {
    ix_.for_each(tools::GroupIndex::kPlane, g, [&](std::uint32_t i) {
        Tags t;
        t.material = std::int32_t(d_.planes[i].tag.material);
        t.group = std::int32_t(g);
        t.primitive = kPlane;
        t.prototype = prototype;
        t.instance = instance;
        planes_.push_back({i, T, t});
    });
}

void MeshBuilder::add_planes(Mesh& m, Bbox3<double> xy) {
    if (xy.empty()) xy = m.box;
    for (const PendingPlane& pp : planes_) {
        const PlaneDesc& x = d_.planes[pp.plane];
        const Vec3d p = pp.T.apply_point(vertex(x.point));
        Vec3d n = pp.T.apply_normal(vertex(x.normal));
        if (!(length_squared(n) > 0)) throw Error(where(d_, pp.tags.group), 0, "plane " + std::to_string(pp.plane + 1) + " has a zero normal");
        n = normalize(n);
        if (std::abs(n.z) < 1e-9) {
            ++vertical_planes_;
            continue;
        }
        Bbox3<double> b = xy;
        if (b.empty()) b = {p - Vec3d(1.0), p + Vec3d(1.0)};
        auto z_at = [&](double x0, double y0) { return p.z - (n.x * (x0 - p.x) + n.y * (y0 - p.y)) / n.z; };
        const std::int64_t a = m.point({b.lo.x, b.lo.y, z_at(b.lo.x, b.lo.y)});
        const std::int64_t c = m.point({b.hi.x, b.lo.y, z_at(b.hi.x, b.lo.y)});
        const std::int64_t e = m.point({b.hi.x, b.hi.y, z_at(b.hi.x, b.hi.y)});
        const std::int64_t f = m.point({b.lo.x, b.hi.y, z_at(b.lo.x, b.hi.y)});
        m.cell({a, c, e, f}, pp.tags);
    }
    planes_.clear();
}

void MeshBuilder::finish_notes() {
    if (dems_skipped_)
        notes_.push_back(std::to_string(dems_skipped_) + " dem object(s) left out (no raster reader in this program)");
    if (vertical_planes_) notes_.push_back(std::to_string(vertical_planes_) + " vertical plane(s) left out");
    dems_skipped_ = vertical_planes_ = 0;
}

}  // namespace ararat::vtk_detail
