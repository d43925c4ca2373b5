// Scene statistics: counts, bounds and areas through groups and clones (see scene_stats.hpp).
#include "ararat/io/scene_stats.hpp"

// The primitive types are measured through their traits (scene/primitive_traits.hpp), which
// this adapter may include although io/ headers may not: they hold the types' geometry.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/core/type_list.hpp"
#include "ararat/geometry/elliptic.hpp"
#include "ararat/scene/primitive_traits.hpp"

namespace ararat::io {
namespace {

std::uint64_t sat_add(std::uint64_t a, std::uint64_t b) {
    return a > std::numeric_limits<std::uint64_t>::max() - b
               ? std::numeric_limits<std::uint64_t>::max()
               : a + b;
}

constexpr std::size_t kTypes = PrimitiveDescs::size;

/// Where the count kinds of each primitive type start in count_kinds(), and how many there are.
constexpr std::array<std::size_t, kTypes + 1> kind_offsets() {
    std::array<std::size_t, kTypes + 1> off{};
    std::size_t k = 0;
    for_each_type<PrimitiveDescs>([&]<class P>() {
        off[type_index_v<P, PrimitiveDescs>] = k;
        k += PrimitiveTraits<P>::counts.size();
    });
    off[kTypes] = k;
    return off;
}
constexpr std::array<std::size_t, kTypes + 1> kKindOffset = kind_offsets();
constexpr std::size_t kKinds = kKindOffset[kTypes];

template <class P>
constexpr std::size_t kind_of(const P& x) {
    return kKindOffset[type_index_v<P, PrimitiveDescs>] + PrimitiveTraits<P>::count_kind(x);
}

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
    StatsComputer(const SceneDescription& d, const SceneStatsOptions& o) : d_(d) {
        const std::size_t G = d.groups.size();
        for_each_type<PrimitiveDescs>([&]<class P>() {
            constexpr std::size_t t = type_index_v<P, PrimitiveDescs>;
            build_csr(G, primitives_of<P>(d), ix_.offset[t], ix_.items[t]);
        });
        ix_.clone_offset.assign(G + 1, 0);
        for (const auto& c : d.clones) ++ix_.clone_offset[c.group + 1];
        for (std::size_t g = 0; g < G; ++g) ix_.clone_offset[g + 1] += ix_.clone_offset[g];
        ix_.clone_items.resize(d.clones.size());
        std::vector<std::uint32_t> fill(ix_.clone_offset.begin(), ix_.clone_offset.end() - 1);
        for (std::uint32_t i = 0; i < d.clones.size(); ++i)
            ix_.clone_items[fill[d.clones[i].group]++] = i;
        mat_area_.assign(d.materials.size(), 0.0);
        mat_count_.assign(d.materials.size(), 0);
        PrimitiveSources src;
        if (o.load_dem)
            src.dem_raster = [&](const DemDesc& dem) -> std::optional<DemRaster> { return o.load_dem(dem); };
        data_.prepare(d, src);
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
            s.rendered.n.assign(content_.begin(), content_.begin() + std::ptrdiff_t(kKinds));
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
        // the caveats of types measured without their data (DEMs without their rasters), then
        // of the infinite ones
        for_each_type<PrimitiveDescs>([&]<class P>() {
            using Traits = PrimitiveTraits<P>;
            if constexpr (requires { Traits::unmeasured_note; }) {
                bool missing = false;
                for (std::uint32_t i = 0; i < primitives_of<P>(d_).size(); ++i)
                    missing = missing || !Traits::measured(data_.of<P>(i));
                if (missing && rendered(s, type_index_v<P, PrimitiveDescs>)) s.notes.push_back(Traits::unmeasured_note);
            }
        });
        for_each_type<PrimitiveDescs>([&]<class P>() {
            using Traits = PrimitiveTraits<P>;
            if constexpr (Traits::infinite)
                if (rendered(s, type_index_v<P, PrimitiveDescs>))
                    s.notes.push_back(std::string(Traits::counts[0].label) +
                                      " are infinite: not included in bounds or areas");
        });
        s.memory_bytes = description_memory_bytes(d_);
        return s;
    }

private:
    /// Whether any primitive of type t is rendered.
    static bool rendered(const SceneStats& s, std::size_t t) {
        for (std::size_t k = kKindOffset[t]; k < kKindOffset[t + 1]; ++k)
            if (s.rendered.n[k]) return true;
        return false;
    }
    bool any_infinite_rendered(const SceneStats& s) const {
        bool any = false;
        for_each_type<PrimitiveDescs>([&]<class P>() {
            if constexpr (PrimitiveTraits<P>::infinite) any = any || rendered(s, type_index_v<P, PrimitiveDescs>);
        });
        return any;
    }

    PrimitiveCounts stored_counts() const {
        PrimitiveCounts c;
        for_each_type<PrimitiveDescs>([&]<class P>() {
            const auto& v = primitives_of<P>(d_);
            if constexpr (PrimitiveTraits<P>::counts.size() == 1)
                c.n[kKindOffset[type_index_v<P, PrimitiveDescs>]] = v.size();
            else
                for (const P& x : v) ++c.n[kind_of(x)];
        });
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

    /// Rendered counts of group g's contents: kKinds counts from content_[g * kKinds].
    std::uint64_t* content(std::uint32_t g) { return content_.data() + std::size_t(g) * kKinds; }

    void memo_counts() {
        const std::size_t G = d_.groups.size();
        content_.assign(G * kKinds, 0);
        clone_content_.assign(G, 0);
        group_visits_.assign(G, 0);
        for (std::uint32_t g : order_) {
            std::uint64_t* c = content(g);
            for_each_type<PrimitiveDescs>([&]<class P>() {
                constexpr std::size_t t = type_index_v<P, PrimitiveDescs>;
                if constexpr (PrimitiveTraits<P>::counts.size() == 1)
                    c[kKindOffset[t]] = ix_.offset[t][g + 1] - ix_.offset[t][g];
                else
                    for (std::uint32_t k = ix_.offset[t][g]; k < ix_.offset[t][g + 1]; ++k)
                        ++c[kind_of(primitives_of<P>(d_)[ix_.items[t][k]])];
            });
            std::uint64_t clones = 0, visits = 1;
            auto add = [&](std::uint32_t o) {
                const std::uint64_t* oc = content(o);
                for (std::size_t k = 0; k < kKinds; ++k) c[k] = sat_add(c[k], oc[k]);
            };
            for (std::uint32_t ch : d_.groups[g].children)
                if (!d_.groups[ch].is_definition) {
                    add(ch);
                    clones = sat_add(clones, clone_content_[ch]);
                    visits = sat_add(visits, group_visits_[ch]);
                }
            for (std::uint32_t k = ix_.clone_offset[g]; k < ix_.clone_offset[g + 1]; ++k) {
                const std::uint32_t t = d_.clones[ix_.clone_items[k]].target;
                add(t);
                clones = sat_add(clones, sat_add(1, clone_content_[t]));
                visits = sat_add(visits, group_visits_[t]);
            }
            clone_content_[g] = clones;
            group_visits_[g] = visits;
        }
    }

    // ---- per-primitive bounds and areas under T (exact) ----
    void primitives(std::uint32_t g, const Transform& T, Bbox3<double>& box) {
        const MeasureFrame f(d_, T);
        for_each_type<PrimitiveDescs>([&]<class P>() {
            constexpr std::size_t t = type_index_v<P, PrimitiveDescs>;
            const auto& list = primitives_of<P>(d_);
            for (std::uint32_t k = ix_.offset[t][g]; k < ix_.offset[t][g + 1]; ++k) {
                const std::uint32_t i = ix_.items[t][k];
                const Measure m = PrimitiveTraits<P>::measure(list[i], f, data_.of<P>(i));
                box.extend(m.box);
                const PrimTag& tag = list[i].tag;
                if (tag.material < mat_area_.size()) {
                    mat_area_[tag.material] += m.area;
                    mat_count_[tag.material] += 1;
                }
            }
        });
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
        s.unbounded = any_infinite_rendered(s);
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
                const detail::LinearInfo li = detail::linear_info(X);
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
        s.unbounded = any_infinite_rendered(s);
    }

    const SceneDescription& d_;
    Index ix_;
    PrimitiveData data_;
    std::vector<std::uint32_t> order_;
    std::vector<std::uint64_t> content_;  ///< kKinds rendered counts per group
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
    return ararat::detail::ellipsoid_area(a, b, c);  // Carlson R_G (geometry/elliptic.hpp)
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
    for_each_primitive_list(d, [&](const auto& list) { n += vec_bytes(list); });
    for (const auto& m : d.dems) n += str_bytes(m.filename);
    n += vec_bytes(d.vertex_normals) + vec_bytes(d.vertex_uv) + vec_bytes(d.warnings);
    for (const auto& w : d.warnings) n += str_bytes(w);
    return n;
}

const std::vector<CountKind>& count_kinds() {
    static const std::vector<CountKind> kinds = [] {
        std::vector<CountKind> k;
        for_each_type<PrimitiveDescs>([&]<class P>() {
            for (const PrimitiveCount& c : PrimitiveTraits<P>::counts) k.push_back({c.key, c.label});
        });
        return k;
    }();
    return kinds;
}

std::uint64_t PrimitiveCounts::operator[](std::string_view key) const {
    const auto& kinds = count_kinds();
    for (std::size_t k = 0; k < kinds.size(); ++k)
        if (key == kinds[k].key) return k < n.size() ? n[k] : 0;
    throw std::out_of_range("no primitive count '" + std::string(key) + "'");
}

SceneStats compute_scene_stats(const SceneDescription& scene, const SceneStatsOptions& options) {
    return StatsComputer(scene, options).run(options.exact_budget);
}

SceneStats compute_scene_stats(const SceneDescription& scene, std::uint64_t exact_budget) {
    SceneStatsOptions o;
    o.exact_budget = exact_budget;
    return compute_scene_stats(scene, o);
}

}  // namespace ararat::io
