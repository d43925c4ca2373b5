// Writer of the extended Wavefront dialect and the material library (docs/scene-format.md,
// "Writing scenes"): the inverse of wavefront_reader.cpp and material_library.cpp. The text of
// every file is built in memory (scene_files), then written to temporaries and renamed.
//
// Reading back must give the same description, so the object file follows the reader's rules:
// vertices in their order (absolute indices); the group tree in pre-order, which is the order
// in which the reader numbers boxes; and the primitives of each list in their order, each in a
// "slot" of its group's box (before its first sub-box, between two, or after the last) chosen
// so that the slots of one list never go backwards through the file.
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_writer.hpp"

namespace ararat::io {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxIndent = 8;  ///< box levels indented (files may nest thousands deep)

bool same_bits(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool is_identity(const std::array<double, 9>& m) {
    const Transform id;
    for (std::size_t i = 0; i < 9; ++i)
        if (!same_bits(m[i], id.m[i])) return false;
    return true;
}

bool is_identity(const Transform& t) {
    return is_identity(t.m) && same_bits(t.t.x, 0) && same_bits(t.t.y, 0) && same_bits(t.t.z, 0);
}

/// A 1-point table at wavelength 0: what the readers make of a number (constant spectrum).
bool is_constant(const Tabulated& t) { return t.x.size() == 1 && t.x[0] == 0.0; }

/// Refines w towards a vector that normalize() maps to n exactly: for r = 1/|w| as normalize
/// computes it, each component becomes a double near n_i / r that r maps back to n_i.
bool refine_preimage(Vec3d n, Vec3d& w) {
    for (int iteration = 0; iteration < 4; ++iteration) {
        const double r = 1.0 / length(w);
        for (std::size_t i = 0; i < 3; ++i) {
            const double t = n[i] / r;
            for (double c : {t, std::nextafter(t, HUGE_VAL), std::nextafter(t, -HUGE_VAL)})
                if (c * r == n[i]) {
                    w[i] = c;
                    break;
                }
        }
        if (normalize(w) == n) return true;
    }
    return false;
}

/// A vector that the reader's normalisation of `!n` (core/vec.hpp) maps to n bit for bit: n
/// itself when normalising it changes nothing (about 60 % of unit vectors), else a scaled copy
/// refined component by component. Scales first just above 1 (where every component's
/// preimage interval holds a double), then spread over (1, 2). n itself when none is found
/// (n is not a normalisation, or one of the rare normals (about 1 in 10^7) whose preimages the
/// search misses: it then reads back within a few units in the last place).
Vec3d normal_preimage(Vec3d n) {
    if (normalize(n) == n) return n;
    double largest = 1;  // the largest component's significand, in [1, 2)
    for (std::size_t i = 0; i < 3; ++i)
        if (n[i] != 0) {
            int e;
            largest = std::max(largest, 2 * std::frexp(std::abs(n[i]), &e));
        }
    const double near_one = 2.0 / largest;
    Vec3d w;
    for (int j = 1; j <= 8; ++j) {
        w = n * (1 + (near_one - 1) * j / 9.0);
        if (refine_preimage(n, w)) return w;
    }
    double f = 0;
    for (int j = 1; j <= 65536; ++j) {
        f += 0.6180339887498949;  // golden-ratio steps: evenly spread scales
        f -= std::floor(f);
        w = n * (1 + f);
        if (refine_preimage(n, w)) return w;
    }
    return n;
}

/// `digits` >= 17: the shortest text that reads back as v; else v to `digits` significant digits.
std::string format_number(double v, int digits = 17) {
    char buf[64];
    const auto r = digits >= 17
                       ? std::to_chars(buf, buf + sizeof buf, v)
                       : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general,
                                       std::max(digits, 1));
    return std::string(buf, r.ptr);
}

/// File-name characters kept in generated names; others become '_'.
std::string sanitize(std::string_view s) {
    std::string r;
    for (char c : s) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                        c == '.' || c == '_' || c == '-';
        r += ok ? c : '_';
    }
    return r.empty() ? std::string("scene") : r;
}

std::string absolute_normal(const std::string& p) {
    return fs::absolute(fs::path(p)).lexically_normal().string();
}

class SceneWriter {
public:
    SceneWriter(const SceneDescription& d, const std::string& objects, const WriteSceneOptions& o)
        : d_(d), opt_(o), objects_(objects) {
        if (objects_.empty()) throw Error("write_scene: empty object file path");
        matlib_ = o.matlib.empty() ? fs::path(objects_).replace_extension(".matlib").string() : o.matlib;
        if (absolute_normal(matlib_) == absolute_normal(objects_))
            fail(objects_, "the material library and the object file are the same file");
        obj_dir_ = fs::path(objects_).parent_path().string();
        lib_dir_ = fs::path(matlib_).parent_path().string();
        stem_ = sanitize(fs::path(matlib_).stem().string());
        claim(objects_);
        claim(matlib_);
    }

    std::vector<SceneFile> run() {
        write_library();
        write_objects();
        std::vector<SceneFile> files{{objects_, std::move(obj_)}, {matlib_, std::move(lib_)}};
        for (SceneFile& f : aux_) files.push_back(std::move(f));
        return files;
    }

private:
    [[noreturn]] static void fail(const std::string& file, const std::string& msg) {
        throw Error(file, 0, msg);
    }

    /// A word of the format: no blank or control character (they separate words), no '#'
    /// (it starts a comment), not empty.
    static const std::string& word(const std::string& s, const std::string& file, const char* what) {
        bool ok = !s.empty();
        for (unsigned char c : s)
            if (c <= ' ' || c == 0x7f || c == '#') ok = false;
        if (!ok)
            fail(file, std::string(what) + " '" + s +
                           "' cannot be written: the scene format splits words at blanks and starts comments "
                           "at '#'");
        return s;
    }

    std::string number(double v, const std::string& file, const std::string& what, int digits = 17) const {
        if (!std::isfinite(v)) fail(file, what + " is not a finite number");
        return format_number(v, digits);
    }

    /// The key of a written file's path: absolute, and lower-case for case-insensitive file systems.
    static std::string claim_key(const std::string& path) {
        std::string k = absolute_normal(path);
        for (char& c : k) c = char(std::tolower(static_cast<unsigned char>(c)));
        return k;
    }
    void claim(const std::string& path) { claimed_.insert(claim_key(path)); }

    /// How `target` is named in a file of folder `from_dir` (PathStyle).
    std::string path_ref(const std::string& target, const std::string& from_dir, const std::string& file) const {
        std::string r;
        if (opt_.paths == PathStyle::relative) {
            std::error_code ec;
            const fs::path t = fs::weakly_canonical(fs::absolute(target), ec);
            const fs::path base = fs::weakly_canonical(fs::absolute(from_dir.empty() ? "." : from_dir), ec);
            if (!t.empty() && !base.empty()) r = t.lexically_relative(base).string();
        }
        if (r.empty() || r == ".") r = absolute_normal(target);
        return word(r, file, "the path");
    }

    /// A new file beside the library, STEM.NAME[.KEY].EXT (made unique); returns its name.
    std::string add_aux(const std::string& material, const std::string& key, const char* ext, std::string text) {
        const std::string base = stem_ + "." + sanitize(material) + (key.empty() ? "" : "." + key);
        std::string name = base + "." + ext;
        for (int k = 2; claimed_.count(claim_key((fs::path(lib_dir_) / name).string())); ++k)
            name = base + "-" + std::to_string(k) + "." + ext;
        const std::string path = (fs::path(lib_dir_) / name).string();
        claim(path);
        aux_.push_back({path, std::move(text)});
        return name;
    }

    // ---- the material library ----

    /// A spectrum file of rows `wavelength a [b]`; returns its name.
    std::string spectrum_file(const MaterialDesc& m, const std::string& key, const Tabulated& a,
                              const Tabulated* b) {
        const std::string what = "material '" + m.name + "'";
        if (a.x.size() != a.y.size() || (b && b->y.size() != a.x.size()))
            fail(matlib_, what + ": a spectrum needs one value per wavelength");
        std::string t = "# wavelength_nm " + (key.empty() ? std::string("reflectance") : key) +
                        (b ? " transmittance" : "") + " (material '" + m.name + "')\n";
        for (std::size_t i = 0; i < a.x.size(); ++i) {
            if (!(a.x[i] > 0) || (i > 0 && !(a.x[i] > a.x[i - 1])))
                fail(matlib_, what + ": spectrum wavelengths must be positive and increase");
            t += number(a.x[i], matlib_, what + ": a wavelength") + ' ' + number(a.y[i], matlib_, what + ": a value");
            if (b) t += ' ' + number(b->y[i], matlib_, what + ": a value");
            t += '\n';
        }
        return add_aux(m.name, key, "dat", std::move(t));
    }

    /// A number (constant) or a one-value-column spectrum file.
    std::string value_or_file(const MaterialDesc& m, const std::string& key, const Tabulated& t) {
        if (t.x.empty() || t.x.size() != t.y.size())
            fail(matlib_, "material '" + m.name + "': " + (key.empty() ? "the reflectance" : key) + " has no values");
        if (is_constant(t)) return number(t.y[0], matlib_, "material '" + m.name + "': " + key);
        return spectrum_file(m, key, t, nullptr);
    }

    std::string srm_line(const MaterialDesc& m) {
        const Tabulated &r = m.reflectance, &t = m.transmittance;
        const bool pt = m.p_transmit >= 0;
        const std::string p = pt ? number(m.p_transmit, matlib_, "material '" + m.name + "': P_T") : "";
        if (t.x.empty()) {
            const std::string s = "srm " + m.name + ' ' + value_or_file(m, "", r);
            return pt ? s + ' ' + p : s;
        }
        if (!is_constant(r) && !is_constant(t) && !r.x.empty() && r.x == t.x) {
            const std::string s = "srm " + m.name + ' ' + spectrum_file(m, "", r, &t);
            return pt ? s + ' ' + p : s;
        }
        std::string s = "srm " + m.name + " rho=" + value_or_file(m, "rho", r) + " tau=" + value_or_file(m, "tau", t);
        return pt ? s + " pt=" + p : s;
    }

    std::string vpd_line(const MaterialDesc& m) {
        std::string s = "vpd " + m.name;
        for (const auto& [k, v] : m.params) {
            std::string value = v;
            if (k == "omega") {
                // a number as written when it is the stored constant, else the stored table
                double x;
                const auto r = std::from_chars(v.data() + (v.size() && v[0] == '+'), v.data() + v.size(), x);
                const bool as_written = r.ec == std::errc() && r.ptr == v.data() + v.size() &&
                                        is_constant(m.reflectance) && x == m.reflectance.y[0];
                if (!as_written) value = value_or_file(m, "omega", m.reflectance);
            }
            s += ' ' + word(k, matlib_, "a vpd parameter name") + '=' + word(value, matlib_, "a vpd parameter");
        }
        return s;
    }

    std::string matmap_line(const MaterialDesc& m) {
        std::string t = "# material map of '" + m.name + "'\nmaterial_map: " +
                        path_ref(m.image, lib_dir_, matlib_) + "\nattributes:\n";
        for (const auto& [dn, name] : m.dn_materials)
            t += std::to_string(dn) + ' ' + word(name, matlib_, "a material-map material name") + '\n';
        return "matmap " + m.name + ' ' + add_aux(m.name, "", "matmap", std::move(t));
    }

    std::string bump_line(const MaterialDesc& m) {
        std::string s = "bump " + m.name + ' ' + path_ref(m.image, lib_dir_, matlib_);
        if (!m.bump_mode.empty()) s += ' ' + word(m.bump_mode, matlib_, "a bump mode");
        if (!m.components.empty()) s += " material=" + d_.materials[m.components[0]].name;
        if (!std::isnan(m.bump_height))
            s += " height=" + number(m.bump_height, matlib_, "material '" + m.name + "': bump height");
        return s;
    }

    std::string definition(const MaterialDesc& m) {
        word(m.name, matlib_, "the material name");
        using K = MaterialDesc::Kind;
        switch (m.kind) {
            case K::srm: return srm_line(m);
            case K::transparent: return "transparent " + m.name;
            case K::mix: {
                if (m.components.size() != m.weights.size() || m.components.empty())
                    fail(matlib_, "material '" + m.name + "': a mix needs one weight per component");
                std::string s = "mix " + m.name;
                for (std::size_t i = 0; i < m.components.size(); ++i)
                    s += ' ' + d_.materials[m.components[i]].name + ' ' +
                         number(m.weights[i], matlib_, "material '" + m.name + "': a mix weight");
                return s;
            }
            case K::rpv: {
                std::string s = "rpv " + m.name + " rho0=" + value_or_file(m, "rho0", m.rpv_rho0) +
                                " k=" + value_or_file(m, "k", m.rpv_k) +
                                " theta=" + value_or_file(m, "theta", m.rpv_theta);
                if (!m.rpv_rhoc.x.empty()) s += " rhoc=" + value_or_file(m, "rhoc", m.rpv_rhoc);
                return s;
            }
            case K::vpd: return vpd_line(m);
            case K::matmap: return matmap_line(m);
            case K::bump: return bump_line(m);
            case K::reflectance_map: {
                std::string s = "srmmap " + m.name + ' ' + path_ref(m.image, lib_dir_, matlib_);
                for (std::size_t i = 0; i < m.map_wavelengths.size(); ++i)
                    s += (i ? "," : " nm=") + number(m.map_wavelengths[i], matlib_,
                                                     "material '" + m.name + "': a wavelength");
                return s;
            }
        }
        fail(matlib_, "material '" + m.name + "': unknown kind");
    }

    static bool builtin(const MaterialDesc& m) { return m.name == "WHITE" || m.name == "TRANSPARENT"; }

    /// Materials a definition names (mix components, a bump map's material), checked.
    std::vector<std::uint32_t> dependencies(const MaterialDesc& m) const {
        using K = MaterialDesc::Kind;
        if (m.kind != K::mix && m.kind != K::bump) return {};
        for (std::uint32_t c : m.components)
            if (c >= d_.materials.size() || !d_.materials[c].defined)
                fail(matlib_, "material '" + m.name + "' names a material that is not defined");
        return m.components;
    }

    /// The library: definitions in an order the reader accepts, then the `ground` lines. Sets
    /// placeholders_ when the description's order of materials is not one (a name used by
    /// `usemtl` before its library was read, or never defined): the object file then names
    /// every material before loading the library, which fills them in place.
    void write_library() {
        const auto& ms = d_.materials;
        const std::size_t n = ms.size();
        std::vector<std::uint32_t> order;
        for (std::uint32_t k = 0; k < n; ++k) {
            if (builtin(ms[k])) continue;
            if (!ms[k].defined) placeholders_ = true;
            for (std::uint32_t c : dependencies(ms[k]))
                if (c >= k) placeholders_ = true;
        }
        // depth first, dependencies before what names them (the description's order when it works)
        std::vector<char> state(n, 0);  // 0 new, 1 being visited, 2 done
        for (std::uint32_t k = 0; k < n; ++k) {
            std::vector<std::pair<std::uint32_t, std::size_t>> stack{{k, 0}};
            while (!stack.empty()) {
                auto [j, next] = stack.back();
                if (next == 0) {
                    if (state[j] == 2) {
                        stack.pop_back();
                        continue;
                    }
                    if (state[j] == 1) fail(matlib_, "material '" + ms[j].name + "' contains itself");
                    state[j] = 1;
                }
                const std::vector<std::uint32_t> dep = dependencies(ms[j]);
                if (next < dep.size()) {
                    ++stack.back().second;
                    stack.push_back({dep[next], 0});
                    continue;
                }
                state[j] = 2;
                if (ms[j].defined && !builtin(ms[j])) order.push_back(j);
                stack.pop_back();
            }
        }
        lib_ = "# material library written by libararat (docs/scene-format.md#writing-scenes)\n";
        for (std::uint32_t k : order) lib_ += definition(ms[k]) + '\n';
        std::string ground;
        for (const MaterialDesc& m : ms)
            if (m.ground) {
                if (!m.defined) fail(matlib_, "material '" + m.name + "' is ground but not defined");
                ground += ' ' + word(m.name, matlib_, "the material name");
            }
        if (!ground.empty()) lib_ += "ground" + ground + '\n';
    }

    // ---- the object file ----

    void line(const std::string& s) {
        obj_.append(2 * std::min(depth_, kMaxIndent), ' ');
        obj_ += s;
        obj_ += '\n';
    }

    /// Writes every vertex up to index k that is not written yet, with its `!n` and `!local`.
    void need(std::uint32_t k) {
        if (k >= d_.vertices.size())
            fail(objects_, "vertex index " + std::to_string(k) + " out of range (" +
                               std::to_string(d_.vertices.size()) + " vertices)");
        for (; written_ <= k; ++written_) {
            const std::uint32_t i = written_;
            const Vec3d& v = d_.vertices[i];
            const std::string what = "vertex " + std::to_string(i + 1);
            line("v " + number(v.x, objects_, what, opt_.precision) + ' ' +
                 number(v.y, objects_, what, opt_.precision) + ' ' + number(v.z, objects_, what, opt_.precision));
            if (i < d_.vertex_normals.size() && !std::isnan(d_.vertex_normals[i].x)) {
                const Vec3d w = normal_preimage(d_.vertex_normals[i]);
                line("!n " + std::to_string(i + 1) + ' ' + number(w.x, objects_, what + ": normal") + ' ' +
                     number(w.y, objects_, what + ": normal") + ' ' + number(w.z, objects_, what + ": normal"));
            }
            if (i < d_.vertex_uv.size() && !std::isnan(d_.vertex_uv[i].x) && !std::isnan(d_.vertex_uv[i].y))
                line("!local " + std::to_string(i + 1) + ' ' + number(d_.vertex_uv[i].x, objects_, what + ": u") +
                     ' ' + number(d_.vertex_uv[i].y, objects_, what + ": v"));
        }
    }

    /// 1-based index of vertex k (already written by need()).
    static std::string index(std::uint32_t k) { return std::to_string(std::uint64_t(k) + 1); }

    void use(const PrimTag& tag) {
        if (tag.material >= d_.materials.size())
            fail(objects_, "material index " + std::to_string(tag.material) + " out of range");
        if (tag.material == material_) return;
        line("usemtl " + word(d_.materials[tag.material].name, objects_, "the material name"));
        material_ = tag.material;
    }

    std::string r(double v) const { return ' ' + number(v, objects_, "a number"); }

    /// The last (largest) vertex index a statement names (0 for a DEM or a clone: none).
    static std::uint32_t last_vertex(const TriangleDesc& t) { return std::max({t.v[0], t.v[1], t.v[2]}); }
    static std::uint32_t last_vertex(const DiscDesc& p) { return std::max(p.centre, p.normal); }
    static std::uint32_t last_vertex(const SphereDesc& p) { return p.centre; }
    static std::uint32_t last_vertex(const CylinderDesc& p) { return std::max(p.base, p.top); }
    static std::uint32_t last_vertex(const EllipsoidDesc& p) { return p.base; }
    static std::uint32_t last_vertex(const SpheroidDesc& p) { return std::max(p.base, p.tip); }
    static std::uint32_t last_vertex(const PlaneDesc& p) { return std::max(p.normal, p.point); }
    static std::uint32_t last_vertex(const DemDesc&) { return 0; }
    static std::uint32_t last_vertex(const CloneDesc&) { return 0; }

    void write(const TriangleDesc& t) {
        need(last_vertex(t));
        use(t.tag);
        line("f " + index(t.v[0]) + ' ' + index(t.v[1]) + ' ' + index(t.v[2]));
    }
    void write(const DiscDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line("disc " + index(p.centre) + ' ' + index(p.normal) + r(p.radius));
    }
    void write(const SphereDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line("sph " + index(p.centre) + r(p.radius));
    }
    void write(const CylinderDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line((p.capped ? "ccyl " : "cyl ") + index(p.base) + ' ' + index(p.top) + r(p.radius));
    }
    void write(const EllipsoidDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line("ell " + index(p.base) + r(p.semi_axes.x) + r(p.semi_axes.y) + r(p.semi_axes.z));
    }
    void write(const SpheroidDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line("spheroid " + index(p.base) + ' ' + index(p.tip) + r(p.radius));
    }
    void write(const PlaneDesc& p) {
        need(last_vertex(p));
        use(p.tag);
        line("plane " + index(p.normal) + ' ' + index(p.point));
    }
    void write(const DemDesc& p) {
        use(p.tag);
        std::string file = p.filename;
        if (p.raster) {  // held in memory: a raster file beside the object file
            const fs::path f = fs::path(obj_dir_) / (sanitize(fs::path(objects_).stem().string()) + ".dem" +
                                                     std::to_string(++memory_dems_) + ".tif");
            file = f.string();
            if (claimed_.count(claim_key(file))) fail(file, "a file of the written scene would be written twice");
            claim(file);
            aux_.push_back({file, std::string(), p.raster});
        }
        std::string s = "dem -filename " + path_ref(file, obj_dir_, objects_);
        if (p.extent_x != 0 || p.extent_y != 0) s += " -extent" + r(p.extent_x) + r(p.extent_y);
        if (p.origin_given) s += " -origin" + r(p.origin.x) + r(p.origin.y) + r(p.origin.z);
        if (!same_bits(p.vertical_scale, 1.0)) s += " -v" + r(p.vertical_scale);
        if (!std::isnan(p.fill)) s += " -fill" + r(p.fill);
        line(s);
    }
    void write(const CloneDesc& c) {
        const Transform& t = c.transform;
        std::string s = "clone" + r(t.t.x) + r(t.t.y) + r(t.t.z);
        if (!is_identity(t.m)) {
            s += " Transform";
            for (double e : t.m) s += r(e);
        }
        line(s + ' ' + clone_name_[c.target]);
    }

    /// The box statements of group g: `g` (an alias first when clones could not find g by its
    /// name: the reader resolves a clone to the first box that was ever given the name),
    /// `#define`, the transform (12 numbers: the 3x3 by columns, then the translation).
    void box_header(std::uint32_t g) {
        const GroupDesc& b = d_.groups[g];
        if (clone_name_[g] != b.name && !clone_name_[g].empty()) line("g " + clone_name_[g]);
        if (!b.name.empty()) line("g " + word(b.name, objects_, "the group name"));
        if (b.is_definition) line("#define");
        if (!is_identity(b.transform)) {
            const auto& m = b.transform.m;
            std::string s = "transformation_matrix";
            for (std::size_t i : {0, 3, 6, 1, 4, 7, 2, 5, 8}) s += r(m[i]);
            line(s + r(b.transform.t.x) + r(b.transform.t.y) + r(b.transform.t.z));
        }
    }

    /// The name each clone target is written with (its own, or a unique alias).
    void name_clone_targets() {
        const auto& gs = d_.groups;
        clone_name_.assign(gs.size(), std::string());
        std::unordered_map<std::string, std::uint32_t> first;
        for (std::uint32_t g = 0; g < gs.size(); ++g)
            if (!gs[g].name.empty()) first.emplace(gs[g].name, g);
        for (const CloneDesc& c : d_.clones) {
            if (c.target >= gs.size()) fail(objects_, "clone of group " + std::to_string(c.target) + ": no such group");
            std::string& name = clone_name_[c.target];
            if (!name.empty()) continue;
            const std::string& own = gs[c.target].name;
            const auto it = first.find(own);
            if (it != first.end() && it->second == c.target) {
                name = own;
                continue;
            }
            name = (own.empty() ? std::string("group") : own) + "~" + std::to_string(c.target);
            while (first.count(name)) name += "~";
            first.emplace(name, c.target);
        }
        for (std::uint32_t g = 0; g < gs.size(); ++g)
            if (clone_name_[g].empty()) clone_name_[g] = gs[g].name;
    }

    /// Numbers the slots of every group in file order: group g has one slot before each of its
    /// sub-boxes and one after the last, slot_ids_[slot_begin_[g] ...] ascending.
    void number_slots() {
        const auto& gs = d_.groups;
        slot_begin_.assign(gs.size() + 1, 0);
        for (std::size_t g = 0; g < gs.size(); ++g)
            slot_begin_[g + 1] = slot_begin_[g] + std::uint32_t(gs[g].children.size() + 1);
        slot_ids_.assign(slot_begin_.back(), 0);
        std::vector<char> seen(gs.size(), 0);
        std::uint32_t next = 0;
        walk([&](std::uint32_t g, std::size_t slot) { slot_ids_[slot_begin_[g] + slot] = next++; },
             [&](std::uint32_t g) {
                 if (seen[g]) fail(objects_, "group " + std::to_string(g) + " is a sub-box twice");
                 seen[g] = 1;
             },
             [](std::uint32_t) {});
        for (std::size_t g = 0; g < gs.size(); ++g)
            if (!seen[g]) fail(objects_, "group " + std::to_string(g) + " is not in the tree of boxes");
    }

    /// Pre-order walk of the box tree without recursion (boxes may nest thousands deep):
    /// slot(g, i) at each slot, open(g) and close(g) around each box (the root included).
    template <class Slot, class Open, class Close>
    void walk(Slot&& slot, Open&& open, Close&& close) const {
        const auto& gs = d_.groups;
        std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0, 0}};
        open(0);
        slot(0, 0);
        while (!stack.empty()) {
            const auto [g, i] = stack.back();
            if (i < gs[g].children.size()) {
                ++stack.back().second;
                const std::uint32_t c = gs[g].children[i];
                if (c >= gs.size() || c == 0) fail(objects_, "group " + std::to_string(g) + ": bad sub-box index");
                open(c);
                stack.push_back({c, 0});
                slot(c, 0);
            } else {
                close(g);
                stack.pop_back();
                if (!stack.empty()) slot(stack.back().first, stack.back().second);
            }
        }
    }

    /// The first slot of group g at or after `from`, or kNone.
    std::uint32_t slot_at_or_after(std::uint32_t g, std::uint32_t from) const {
        const auto b = slot_ids_.begin() + slot_begin_[g], e = slot_ids_.begin() + slot_begin_[g + 1];
        const auto it = std::lower_bound(b, e, from);
        return it == e ? kNone : *it;
    }

    void check_group(std::uint32_t g) const {
        if (g >= d_.groups.size()) fail(objects_, "group index " + std::to_string(g) + " out of range");
    }

    /// Assigns every primitive and clone to a slot. Each list keeps its order (the earliest
    /// slot of the primitive's group that is not before the previous one's: always found for
    /// a description the reader made; otherwise the group's last slot); a clone also comes
    /// after its target's box.
    void assign_slots() {
        const std::size_t nslots = slot_ids_.size();
        std::vector<std::vector<std::uint32_t>> slot_of;  // per list, then clones
        for_each_primitive_list(d_, [&](const auto& list) {
            std::vector<std::uint32_t> s(list.size());
            std::uint32_t from = 0;
            for (std::size_t k = 0; k < list.size(); ++k) {
                const std::uint32_t g = list[k].tag.group;
                check_group(g);
                const std::uint32_t at = slot_at_or_after(g, from);
                s[k] = at != kNone ? (from = at) : slot_ids_[slot_begin_[g + 1] - 1];
            }
            slot_of.push_back(std::move(s));
        });
        {
            std::vector<std::uint32_t> s(d_.clones.size());
            std::uint32_t from = 0;
            for (std::size_t k = 0; k < d_.clones.size(); ++k) {
                const CloneDesc& c = d_.clones[k];
                check_group(c.group);
                const std::uint32_t after = slot_ids_[slot_begin_[c.target + 1] - 1] + 1;
                std::uint32_t at = slot_at_or_after(c.group, std::max(from, after));
                if (at != kNone) from = at;
                else at = slot_at_or_after(c.group, after);
                if (at == kNone)
                    fail(objects_, "clone " + std::to_string(k + 1) + " of group '" + d_.groups[c.target].name +
                                       "' cannot follow that group's box (it is inside it)");
                s[k] = at;
            }
            slot_of.push_back(std::move(s));
        }
        // events grouped by slot; within a slot by list, then in list order
        events_begin_.assign(nslots + 1, 0);
        for (const auto& s : slot_of)
            for (std::uint32_t x : s) ++events_begin_[x + 1];
        for (std::size_t i = 0; i < nslots; ++i) events_begin_[i + 1] += events_begin_[i];
        events_.resize(events_begin_.back());
        std::vector<std::size_t> fill(events_begin_.begin(), events_begin_.end() - 1);
        for (std::uint64_t list = 0; list < slot_of.size(); ++list)
            for (std::uint64_t k = 0; k < slot_of[list].size(); ++k)
                events_[fill[slot_of[list][k]]++] = list << 32 | k;
    }

    /// Calls f on the primitive or clone of event e: (list << 32) | index, the lists in the
    /// order of kPrimitiveLists, then the clones.
    template <class F>
    void visit_event(std::uint64_t e, F&& f) const {
        const std::size_t list = std::size_t(e >> 32), k = std::size_t(e & 0xffffffffu);
        std::size_t i = 0;
        for_each_primitive_list(d_, [&](const auto& l) {
            if (i++ == list) f(l[k]);
        });
        if (list == i) f(d_.clones[k]);
    }

    /// Writes the events of one slot, each list in its order, the lists merged by the last
    /// vertex each statement names: vertices then come out next to their first use.
    void write_slot(std::size_t begin, std::size_t end) {
        std::vector<std::pair<std::size_t, std::size_t>> runs;  // one [begin, end) per list
        for (std::size_t i = begin; i < end; ++i)
            if (runs.empty() || (events_[i] >> 32) != (events_[runs.back().first] >> 32)) runs.push_back({i, i + 1});
            else runs.back().second = i + 1;
        auto key = [&](std::uint64_t e) {
            std::uint32_t v = 0;
            visit_event(e, [&](const auto& p) { v = last_vertex(p); });
            return v;
        };
        for (;;) {
            std::size_t best = runs.size();
            std::uint32_t best_key = 0;
            for (std::size_t r = 0; r < runs.size(); ++r)
                if (runs[r].first < runs[r].second) {
                    const std::uint32_t k = key(events_[runs[r].first]);
                    if (best == runs.size() || k < best_key) {
                        best = r;
                        best_key = k;
                    }
                }
            if (best == runs.size()) return;
            visit_event(events_[runs[best].first++], [&](const auto& p) { write(p); });
        }
    }

    void write_objects() {
        obj_ = "# extended Wavefront scene written by libararat (docs/scene-format.md#writing-scenes)\n";
        if (placeholders_) {
            obj_ += "# every material by name, in the description's order, before the library defines them\n";
            for (std::uint32_t k = 0; k < d_.materials.size(); ++k)
                if (!builtin(d_.materials[k])) {
                    line("usemtl " + word(d_.materials[k].name, objects_, "the material name"));
                    material_ = k;
                }
        }
        const bool beside = absolute_normal(lib_dir_.empty() ? "." : lib_dir_) ==
                            absolute_normal(obj_dir_.empty() ? "." : obj_dir_);
        line("mtllib " + (beside ? word(fs::path(matlib_).filename().string(), objects_, "the path")
                                 : path_ref(matlib_, obj_dir_, objects_)));
        if (d_.groups.empty()) fail(objects_, "no root group");
        name_clone_targets();
        number_slots();
        assign_slots();
        std::uint32_t slot = 0;
        std::vector<std::uint32_t> saved;  // the material in effect when each open box began
        walk(
            [&](std::uint32_t, std::size_t) {
                write_slot(events_begin_[slot], events_begin_[slot + 1]);
                ++slot;
            },
            [&](std::uint32_t g) {
                if (g != 0) {
                    line("!{");
                    ++depth_;
                    saved.push_back(material_);
                }
                box_header(g);
            },
            [&](std::uint32_t g) {
                if (g == 0) return;
                --depth_;
                line("!}");
                material_ = saved.back();
                saved.pop_back();
            });
        if (!d_.vertices.empty()) need(std::uint32_t(d_.vertices.size() - 1));
    }

    const SceneDescription& d_;
    WriteSceneOptions opt_;
    std::string objects_, matlib_, obj_dir_, lib_dir_, stem_;
    std::unordered_set<std::string> claimed_;  ///< claim_key of every file being written
    std::string obj_, lib_;
    std::vector<SceneFile> aux_;
    bool placeholders_ = false;
    std::uint32_t written_ = 0;  ///< vertices written so far
    int memory_dems_ = 0;        ///< DEMs held in memory written so far
    std::uint32_t material_ = kNone;  ///< the material in effect at this point of the file
    std::size_t depth_ = 0;
    std::vector<std::string> clone_name_;
    std::vector<std::uint32_t> slot_begin_, slot_ids_;
    std::vector<std::size_t> events_begin_;
    std::vector<std::uint64_t> events_;
};

/// Writes text to a new temporary file in path's folder; returns its path.
std::string write_temporary(const SceneFile& f) {
    const fs::path target(f.path);
    thread_local std::mt19937_64 rng{std::random_device{}()};
    for (int attempt = 0;; ++attempt) {
        char suffix[24];
        std::snprintf(suffix, sizeof suffix, ".%016llx.tmp", static_cast<unsigned long long>(rng()));
        const fs::path tmp = target.parent_path() / ("." + target.filename().string() + suffix);
        std::FILE* out = std::fopen(tmp.string().c_str(), "wbx");  // x: never an existing file
        if (!out) {
            if (errno == EEXIST && attempt < 16) continue;
            throw IoError(f.path, 0, std::string("cannot write: ") + std::strerror(errno));
        }
        const bool ok = std::fwrite(f.text.data(), 1, f.text.size(), out) == f.text.size() &&
                        std::fflush(out) == 0;
        const int err = errno;
        if (std::fclose(out) != 0 || !ok) {
            std::error_code ec;
            fs::remove(tmp, ec);
            throw IoError(f.path, 0, std::string("write failed: ") + std::strerror(ok ? errno : err));
        }
        return tmp.string();
    }
}

}  // namespace

std::vector<SceneFile> scene_files(const SceneDescription& d, const std::string& objects_path,
                                   const WriteSceneOptions& options) {
    return SceneWriter(d, objects_path, options).run();
}

WrittenScene write_scene(const SceneDescription& d, const std::string& objects_path,
                         const WriteSceneOptions& options) {
    const std::vector<SceneFile> files = scene_files(d, objects_path, options);
    for (const SceneFile& f : files)
        if (f.raster && !options.write_dem_raster)
            throw IoError(f.path, 0, "a DEM held in memory needs a raster writer (write_dem_raster: the GDAL adapter)");
    // rasters first (their writer is atomic itself), then the text files, renamed together
    for (const SceneFile& f : files)
        if (f.raster) options.write_dem_raster(*f.raster, f.path);
    std::vector<std::string> temps;
    std::vector<const SceneFile*> text;
    for (const SceneFile& f : files)
        if (!f.raster) text.push_back(&f);
    std::error_code ec;
    try {
        for (const SceneFile* f : text) temps.push_back(write_temporary(*f));
    } catch (...) {
        for (const std::string& t : temps) fs::remove(t, ec);
        throw;
    }
    // the files the library names first, the object file last: it never names a missing file
    for (std::size_t i = text.size(); i-- > 0;) {
        fs::rename(temps[i], text[i]->path, ec);
        if (ec) {
            const std::string why = ec.message();
            for (std::size_t j = 0; j <= i; ++j) fs::remove(temps[j], ec);
            throw IoError(text[i]->path, 0, "cannot move the file into place: " + why);
        }
    }
    WrittenScene w;
    w.objects = files[0].path;
    w.matlib = files[1].path;
    for (const SceneFile& f : files) w.files.push_back(f.path);
    return w;
}

}  // namespace ararat::io
