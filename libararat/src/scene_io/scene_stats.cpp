// Scene statistics: counts, bounds and areas through groups and clones (see scene_stats.hpp).
#include "ararat/io/scene_stats.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/geometry/elliptic.hpp"

namespace ararat::io {
namespace {

/// Eigenvalues of a symmetric 3x3 matrix (cyclic Jacobi).
std::array<double, 3> sym_eigenvalues(std::array<double, 9> a) {
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        const double diag = a[0] * a[0] + a[4] * a[4] + a[8] * a[8];
        if (off <= 1e-32 * diag || off == 0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[3 * p + q];
                if (apq == 0) continue;
                const double app = a[3 * p + p], aqq = a[3 * q + q];
                const double theta = (aqq - app) / (2 * apq);
                const double t =
                    (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
                const double c = 1 / std::sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; ++k) {  // A <- J^T A J
                    const double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {
                    const double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
            }
    }
    return {a[0], a[4], a[8]};
}

/// Area of the ellipsoid {A s : |s| = 1} for a 3x3 (row-major) A: semi-axes are the singular
/// values of A.
double image_ellipsoid_area(const std::array<double, 9>& A) {
    std::array<double, 9> aat{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) aat[3 * i + j] += A[3 * i + k] * A[3 * j + k];
    const auto e = sym_eigenvalues(aat);
    return ellipsoid_area(std::sqrt(std::max(e[0], 0.0)), std::sqrt(std::max(e[1], 0.0)),
                          std::sqrt(std::max(e[2], 0.0)));
}

/// Orthonormal u, v perpendicular to the unit vector n.
void basis(Vec3d n, Vec3d& u, Vec3d& v) {
    const Vec3d a = std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    u = normalize(cross(n, a));
    v = cross(n, u);
}

/// Columns (a, b, c) -> row-major matrix.
std::array<double, 9> from_columns(Vec3d a, Vec3d b, Vec3d c) {
    return {a.x, b.x, c.x, a.y, b.y, c.y, a.z, b.z, c.z};
}

/// A linear map M restricted to this module: similarity test and scale.
struct LinearInfo {
    bool similarity = true;
    double scale2 = 1.0;  ///< s^2 when a similarity
};
LinearInfo linear_info(const Transform& t) {
    const Vec3d c0{t.m[0], t.m[3], t.m[6]}, c1{t.m[1], t.m[4], t.m[7]}, c2{t.m[2], t.m[5], t.m[8]};
    const double s0 = dot(c0, c0), s1 = dot(c1, c1), s2 = dot(c2, c2);
    const double s = (s0 + s1 + s2) / 3.0, tol = 1e-12 * s;
    LinearInfo li;
    li.scale2 = s;
    li.similarity = std::abs(s0 - s) <= tol && std::abs(s1 - s) <= tol && std::abs(s2 - s) <= tol &&
                    std::abs(dot(c0, c1)) <= tol && std::abs(dot(c0, c2)) <= tol &&
                    std::abs(dot(c1, c2)) <= tol;
    return li;
}

/// Extent (half-widths per axis) of the ellipse/ellipsoid c + sum_k a_k cos.. (vectors a_k
/// already mapped): sqrt(sum_k a_k[i]^2).
Vec3d half_widths(std::initializer_list<Vec3d> axes) {
    Vec3d h{0, 0, 0};
    for (const Vec3d& a : axes) h += a * a;
    return {std::sqrt(h.x), std::sqrt(h.y), std::sqrt(h.z)};
}

std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
    return a > std::numeric_limits<std::uint64_t>::max() - b
               ? std::numeric_limits<std::uint64_t>::max()
               : a + b;
}

enum PrimType { kTri, kDisc, kSph, kCyl, kEll, kSpheroid, kPlane, kDem, kTypes };

/// Everything about one group's own primitives and clones, by group (CSR lists).
struct Index {
    std::vector<std::uint32_t> offset[kTypes], items[kTypes];
    std::vector<std::uint32_t> clone_offset, clone_items;
};

template <class Vec>
void build_csr(std::size_t groups, const Vec& prims, std::vector<std::uint32_t>& off,
               std::vector<std::uint32_t>& items) {
    off.assign(groups + 1, 0);
    for (const auto& p : prims) ++off[p.tag.group + 1];
    for (std::size_t g = 0; g < groups; ++g) off[g + 1] += off[g];
    items.resize(prims.size());
    std::vector<std::uint32_t> fill(off.begin(), off.end() - 1);
    for (std::uint32_t i = 0; i < prims.size(); ++i) items[fill[prims[i].tag.group]++] = i;
}

class StatsComputer {
public:
    explicit StatsComputer(const SceneDescription& d) : d_(d) {
        const std::size_t G = d.groups.size();
        build_csr(G, d.triangles, ix_.offset[kTri], ix_.items[kTri]);
        build_csr(G, d.discs, ix_.offset[kDisc], ix_.items[kDisc]);
        build_csr(G, d.spheres, ix_.offset[kSph], ix_.items[kSph]);
        build_csr(G, d.cylinders, ix_.offset[kCyl], ix_.items[kCyl]);
        build_csr(G, d.ellipsoids, ix_.offset[kEll], ix_.items[kEll]);
        build_csr(G, d.spheroids, ix_.offset[kSpheroid], ix_.items[kSpheroid]);
        build_csr(G, d.planes, ix_.offset[kPlane], ix_.items[kPlane]);
        build_csr(G, d.dems, ix_.offset[kDem], ix_.items[kDem]);
        ix_.clone_offset.assign(G + 1, 0);
        for (const auto& c : d.clones) ++ix_.clone_offset[c.group + 1];
        for (std::size_t g = 0; g < G; ++g) ix_.clone_offset[g + 1] += ix_.clone_offset[g];
        ix_.clone_items.resize(d.clones.size());
        std::vector<std::uint32_t> fill(ix_.clone_offset.begin(), ix_.clone_offset.end() - 1);
        for (std::uint32_t i = 0; i < d.clones.size(); ++i)
            ix_.clone_items[fill[d.clones[i].group]++] = i;
        mat_area_.assign(d.materials.size(), 0.0);
        mat_count_.assign(d.materials.size(), 0);
    }

    SceneStats run(std::uint64_t budget) {
        SceneStats s;
        s.files = d_.files.size();
        s.vertices = d_.vertices.size();
        s.groups = d_.groups.size();
        s.clones = d_.clones.size();
        for (const auto& g : d_.groups) s.definition_groups += g.is_definition ? 1 : 0;
        s.stored = stored_counts();
        topological_order();
        memo_counts();
        const bool root_rendered = !d_.groups.empty() && !d_.groups[0].is_definition;
        if (root_rendered) {
            s.rendered = content_[0];
            s.instanced_clones = clone_content_[0];
        }
        // traversal work: primitives, clone instances and group instances visited
        const std::uint64_t work =
            sat_add(sat_add(s.rendered.total(), s.instanced_clones), group_visits_[0]);
        if (root_rendered) {
            if (work <= budget)
                exact(s);
            else
                memoized(s);
        }
        for (std::size_t k = 0; k < d_.materials.size(); ++k) {
            if (mat_count_[k] == 0) continue;
            MaterialStats m;
            m.name = d_.materials[k].name;
            m.kind = material_kind_name(d_.materials[k].kind);
            m.defined = d_.materials[k].defined;
            m.primitives = mat_count_[k];
            m.area = mat_area_[k];
            s.total_area += m.area;
            s.materials.push_back(std::move(m));
        }
        if (s.rendered.dems)
            s.notes.push_back(
                "DEM areas are not included (the raster is not read here); bounds use their origin "
                "and extent");
        if (s.rendered.planes)
            s.notes.push_back("planes are infinite: not included in bounds or areas");
        s.memory_bytes = description_memory_bytes(d_);
        return s;
    }

private:
    PrimitiveCounts stored_counts() const {
        PrimitiveCounts c;
        c.triangles = d_.triangles.size();
        c.discs = d_.discs.size();
        c.spheres = d_.spheres.size();
        for (const auto& y : d_.cylinders) (y.capped ? c.closed_cylinders : c.cylinders)++;
        c.ellipsoids = d_.ellipsoids.size();
        c.spheroids = d_.spheroids.size();
        c.planes = d_.planes.size();
        c.dems = d_.dems.size();
        return c;
    }

    /// Post-order over the DAG (children + clone targets) without recursion.
    void topological_order() {
        const std::size_t G = d_.groups.size();
        std::vector<char> state(G, 0);
        order_.clear();
        std::vector<std::pair<std::uint32_t, std::uint32_t>> st;  // group, next edge
        for (std::uint32_t root = 0; root < G; ++root) {
            if (state[root]) continue;
            st.push_back({root, 0});
            state[root] = 1;
            while (!st.empty()) {
                auto& [g, e] = st.back();
                const auto& ch = d_.groups[g].children;
                const std::uint32_t nc = std::uint32_t(ch.size());
                const std::uint32_t ncl = ix_.clone_offset[g + 1] - ix_.clone_offset[g];
                if (e < nc + ncl) {
                    const std::uint32_t next =
                        e < nc ? ch[e]
                               : d_.clones[ix_.clone_items[ix_.clone_offset[g] + e - nc]].target;
                    ++e;
                    if (next < G && !state[next]) {
                        state[next] = 1;
                        st.push_back({next, 0});
                    }
                } else {
                    order_.push_back(g);
                    st.pop_back();
                }
            }
        }
    }

    void memo_counts() {
        const std::size_t G = d_.groups.size();
        content_.assign(G, {});
        clone_content_.assign(G, 0);
        group_visits_.assign(G, 0);
        for (std::uint32_t g : order_) {
            PrimitiveCounts c;
            c.triangles = own(kTri, g);
            c.discs = own(kDisc, g);
            c.spheres = own(kSph, g);
            for (std::uint32_t k = ix_.offset[kCyl][g]; k < ix_.offset[kCyl][g + 1]; ++k)
                (d_.cylinders[ix_.items[kCyl][k]].capped ? c.closed_cylinders : c.cylinders)++;
            c.ellipsoids = own(kEll, g);
            c.spheroids = own(kSpheroid, g);
            c.planes = own(kPlane, g);
            c.dems = own(kDem, g);
            std::uint64_t clones = 0, visits = 1;
            auto add = [&](const PrimitiveCounts& o) {
                c.triangles = sat_add(c.triangles, o.triangles);
                c.discs = sat_add(c.discs, o.discs);
                c.spheres = sat_add(c.spheres, o.spheres);
                c.cylinders = sat_add(c.cylinders, o.cylinders);
                c.closed_cylinders = sat_add(c.closed_cylinders, o.closed_cylinders);
                c.ellipsoids = sat_add(c.ellipsoids, o.ellipsoids);
                c.spheroids = sat_add(c.spheroids, o.spheroids);
                c.planes = sat_add(c.planes, o.planes);
                c.dems = sat_add(c.dems, o.dems);
            };
            for (std::uint32_t ch : d_.groups[g].children)
                if (!d_.groups[ch].is_definition) {
                    add(content_[ch]);
                    clones = sat_add(clones, clone_content_[ch]);
                    visits = sat_add(visits, group_visits_[ch]);
                }
            for (std::uint32_t k = ix_.clone_offset[g]; k < ix_.clone_offset[g + 1]; ++k) {
                const std::uint32_t t = d_.clones[ix_.clone_items[k]].target;
                add(content_[t]);
                clones = sat_add(clones, sat_add(1, clone_content_[t]));
                visits = sat_add(visits, group_visits_[t]);
            }
            content_[g] = c;
            clone_content_[g] = clones;
            group_visits_[g] = visits;
        }
    }
    std::uint64_t own(int type, std::uint32_t g) const {
        return ix_.offset[type][g + 1] - ix_.offset[type][g];
    }

    // ---- per-primitive bounds and areas under T (exact) ----
    void primitives(std::uint32_t g, const Transform& T, Bbox3<double>& box) {
        const LinearInfo li = linear_info(T);
        auto P = [&](std::uint32_t v) { return T.apply_point(d_.vertices[v]); };
        auto V = [&](Vec3d v) { return T.apply_vector(v); };
        auto credit = [&](const PrimTag& t, double area) {
            if (t.material < mat_area_.size()) {
                mat_area_[t.material] += area;
                mat_count_[t.material] += 1;
            }
        };
        auto ext = [&](Vec3d c, Vec3d h) {
            box.extend(c - h);
            box.extend(c + h);
        };
        for (std::uint32_t k = ix_.offset[kTri][g]; k < ix_.offset[kTri][g + 1]; ++k) {
            const TriangleDesc& t = d_.triangles[ix_.items[kTri][k]];
            const Vec3d a = P(t.v[0]), b = P(t.v[1]), c = P(t.v[2]);
            box.extend(a);
            box.extend(b);
            box.extend(c);
            credit(t.tag, 0.5 * length(cross(b - a, c - a)));
        }
        for (std::uint32_t k = ix_.offset[kDisc][g]; k < ix_.offset[kDisc][g + 1]; ++k) {
            const DiscDesc& q = d_.discs[ix_.items[kDisc][k]];
            Vec3d u, v;
            basis(normalize(d_.vertices[q.normal]), u, v);
            const Vec3d mu = V(u) * q.radius, mv = V(v) * q.radius;
            ext(P(q.centre), half_widths({mu, mv}));
            credit(q.tag, kPi * length(cross(mu, mv)));
        }
        for (std::uint32_t k = ix_.offset[kSph][g]; k < ix_.offset[kSph][g + 1]; ++k) {
            const SphereDesc& q = d_.spheres[ix_.items[kSph][k]];
            const Vec3d a0 = V({q.radius, 0, 0}), a1 = V({0, q.radius, 0}),
                        a2 = V({0, 0, q.radius});
            ext(P(q.centre), half_widths({a0, a1, a2}));
            credit(q.tag, li.similarity ? 4 * kPi * q.radius * q.radius * li.scale2
                                        : image_ellipsoid_area(from_columns(a0, a1, a2)));
        }
        for (std::uint32_t k = ix_.offset[kCyl][g]; k < ix_.offset[kCyl][g + 1]; ++k) {
            const CylinderDesc& q = d_.cylinders[ix_.items[kCyl][k]];
            const Vec3d axis = d_.vertices[q.top] - d_.vertices[q.base];
            Vec3d u, v;
            basis(normalize(axis), u, v);
            const Vec3d mu = V(u) * q.radius, mv = V(v) * q.radius, ma = V(axis);
            const Vec3d h = half_widths({mu, mv});
            ext(P(q.base), h);
            ext(P(q.top), h);
            double wall;
            if (li.similarity) {
                wall = kTwoPi * q.radius * length(axis) * li.scale2;
            } else {  // periodic trapezoid rule: |dP/dtheta x dP/dh| over the wall
                const int n = 512;
                wall = 0;
                for (int i = 0; i < n; ++i) {
                    const double th = kTwoPi * i / n;
                    wall += length(cross(mv * std::cos(th) - mu * std::sin(th), ma));
                }
                wall *= kTwoPi / n;
            }
            const double caps = q.capped ? 2 * kPi * length(cross(mu, mv)) : 0.0;
            credit(q.tag, wall + caps);
        }
        for (std::uint32_t k = ix_.offset[kEll][g]; k < ix_.offset[kEll][g + 1]; ++k) {
            const EllipsoidDesc& q = d_.ellipsoids[ix_.items[kEll][k]];
            const Vec3d a0 = V({q.semi_axes.x, 0, 0}), a1 = V({0, q.semi_axes.y, 0}),
                        a2 = V({0, 0, q.semi_axes.z});
            ext(P(q.base) + V({0, 0, q.semi_axes.z}), half_widths({a0, a1, a2}));
            credit(q.tag, image_ellipsoid_area(from_columns(a0, a1, a2)));
        }
        for (std::uint32_t k = ix_.offset[kSpheroid][g]; k < ix_.offset[kSpheroid][g + 1]; ++k) {
            const SpheroidDesc& q = d_.spheroids[ix_.items[kSpheroid][k]];
            const Vec3d b = d_.vertices[q.base], t = d_.vertices[q.tip];
            const Vec3d half = (t - b) * 0.5;
            Vec3d u, v;
            basis(normalize(half), u, v);
            const Vec3d a0 = V(u) * q.radius, a1 = V(v) * q.radius, a2 = V(half);
            ext(T.apply_point((b + t) * 0.5), half_widths({a0, a1, a2}));
            credit(q.tag, image_ellipsoid_area(from_columns(a0, a1, a2)));
        }
        for (std::uint32_t k = ix_.offset[kPlane][g]; k < ix_.offset[kPlane][g + 1]; ++k)
            credit(d_.planes[ix_.items[kPlane][k]].tag, 0.0);
        for (std::uint32_t k = ix_.offset[kDem][g]; k < ix_.offset[kDem][g + 1]; ++k) {
            const DemDesc& q = d_.dems[ix_.items[kDem][k]];
            box.extend(T.apply_point(q.origin));
            box.extend(T.apply_point(q.origin + Vec3d{q.extent_x, q.extent_y, 0}));
            credit(q.tag, 0.0);
        }
    }

    /// Instance by instance (explicit stack: no recursion however deep the nesting).
    void exact(SceneStats& s) {
        std::vector<std::pair<std::uint32_t, Transform>> st{{0u, Transform{}}};
        while (!st.empty()) {
            auto [g, parent] = st.back();
            st.pop_back();
            const Transform T = parent * d_.groups[g].transform;
            primitives(g, T, s.bounds);
            for (std::uint32_t ch : d_.groups[g].children)
                if (!d_.groups[ch].is_definition) st.push_back({ch, T});
            for (std::uint32_t k = ix_.clone_offset[g]; k < ix_.clone_offset[g + 1]; ++k) {
                const CloneDesc& c = d_.clones[ix_.clone_items[k]];
                st.push_back({c.target, T * c.transform});
            }
        }
        s.unbounded = s.rendered.planes > 0;
    }

    /// Per-group results reused: each group's own primitives once in its parent's frame.
    void memoized(SceneStats& s) {
        s.notes.push_back(
            "large instanced scene: bounds are conservative and areas under non-similarity "
            "clone transforms are scaled by |det|^(2/3)");
        const std::size_t G = d_.groups.size(), M = d_.materials.size();
        struct Memo {
            Bbox3<double> box;
            std::vector<std::pair<std::uint32_t, double>> area;
            std::vector<std::pair<std::uint32_t, std::uint64_t>> count;
        };
        std::vector<Memo> memo(G);
        for (std::uint32_t g : order_) {
            std::fill(mat_area_.begin(), mat_area_.end(), 0.0);
            std::fill(mat_count_.begin(), mat_count_.end(), 0);
            const Transform& T = d_.groups[g].transform;
            Bbox3<double> box;
            primitives(g, T, box);
            auto merge = [&](const Memo& o, const Transform& X, std::uint64_t) {
                box.extend(X.apply_box(o.box));
                const LinearInfo li = linear_info(X);
                const double f =
                    li.similarity ? li.scale2 : std::pow(std::abs(X.determinant()), 2.0 / 3.0);
                for (const auto& [m, a] : o.area) mat_area_[m] += a * f;
                for (const auto& [m, n] : o.count) mat_count_[m] = sat_add(mat_count_[m], n);
            };
            for (std::uint32_t ch : d_.groups[g].children)
                if (!d_.groups[ch].is_definition) merge(memo[ch], T, 1);
            for (std::uint32_t k = ix_.clone_offset[g]; k < ix_.clone_offset[g + 1]; ++k) {
                const CloneDesc& c = d_.clones[ix_.clone_items[k]];
                merge(memo[c.target], T * c.transform, 1);
            }
            memo[g].box = box;
            for (std::uint32_t m = 0; m < M; ++m)
                if (mat_count_[m]) {
                    memo[g].area.push_back({m, mat_area_[m]});
                    memo[g].count.push_back({m, mat_count_[m]});
                }
        }
        std::fill(mat_area_.begin(), mat_area_.end(), 0.0);
        std::fill(mat_count_.begin(), mat_count_.end(), 0);
        for (const auto& [m, a] : memo[0].area) mat_area_[m] = a;
        for (const auto& [m, n] : memo[0].count) mat_count_[m] = n;
        s.bounds = memo[0].box;
        s.unbounded = s.rendered.planes > 0;
    }

    const SceneDescription& d_;
    Index ix_;
    std::vector<std::uint32_t> order_;
    std::vector<PrimitiveCounts> content_;
    std::vector<std::uint64_t> clone_content_;
    std::vector<std::uint64_t> group_visits_;  ///< group instances visited when rendering g
    std::vector<double> mat_area_;
    std::vector<std::uint64_t> mat_count_;
};

template <class V>
std::size_t vec_bytes(const V& v) {
    return v.capacity() * sizeof(typename V::value_type);
}
std::size_t table_bytes(const Tabulated& t) { return vec_bytes(t.x) + vec_bytes(t.y); }
std::size_t str_bytes(const std::string& s) { return s.capacity() > 15 ? s.capacity() + 1 : 0; }

}  // namespace

double ellipsoid_area(double a, double b, double c) {
    if (!(a > 0 && b > 0 && c > 0)) return 0.0;
    return detail::ellipsoid_area(a, b, c);  // Carlson R_G (geometry/elliptic.hpp)
}

const char* material_kind_name(MaterialDesc::Kind k) {
    switch (k) {
        case MaterialDesc::Kind::srm:
            return "srm";
        case MaterialDesc::Kind::transparent:
            return "transparent";
        case MaterialDesc::Kind::mix:
            return "mix";
        case MaterialDesc::Kind::rpv:
            return "rpv";
        case MaterialDesc::Kind::vpd:
            return "vpd";
        case MaterialDesc::Kind::matmap:
            return "matmap";
        case MaterialDesc::Kind::bump:
            return "bump";
        case MaterialDesc::Kind::reflectance_map:
            return "srmmap";
    }
    return "?";
}

std::size_t description_memory_bytes(const SceneDescription& d) {
    std::size_t n = sizeof(SceneDescription);
    n += vec_bytes(d.files);
    for (const auto& f : d.files) n += str_bytes(f);
    n += vec_bytes(d.vertices) + vec_bytes(d.groups) + vec_bytes(d.clones) + vec_bytes(d.materials);
    for (const auto& g : d.groups) n += str_bytes(g.name) + vec_bytes(g.children);
    for (const auto& m : d.materials) {
        n += str_bytes(m.name) + table_bytes(m.reflectance) + table_bytes(m.transmittance) +
             vec_bytes(m.components) + vec_bytes(m.weights) + table_bytes(m.rpv_rho0) +
             table_bytes(m.rpv_k) + table_bytes(m.rpv_theta) + table_bytes(m.rpv_rhoc) +
             vec_bytes(m.params) + str_bytes(m.image) + vec_bytes(m.dn_materials) +
             str_bytes(m.bump_mode);
        for (const auto& [k, v] : m.params) n += str_bytes(k) + str_bytes(v);
        for (const auto& e : m.dn_materials) n += str_bytes(e.second);
    }
    n += vec_bytes(d.triangles) + vec_bytes(d.discs) + vec_bytes(d.spheres) +
         vec_bytes(d.cylinders) + vec_bytes(d.ellipsoids) + vec_bytes(d.spheroids) +
         vec_bytes(d.planes) + vec_bytes(d.dems);
    for (const auto& m : d.dems) n += str_bytes(m.filename);
    n += vec_bytes(d.vertex_normals) + vec_bytes(d.vertex_uv) + vec_bytes(d.warnings);
    for (const auto& w : d.warnings) n += str_bytes(w);
    return n;
}

SceneStats compute_scene_stats(const SceneDescription& scene, std::uint64_t exact_budget) {
    return StatsComputer(scene).run(exact_budget);
}

}  // namespace ararat::io
