// Reader of the ARARAT/librat extended Wavefront dialect (docs/scene-format.md) and plain OBJ.
// One pass over the whole file held in memory: lines and tokens are string_views, numbers go
// through std::from_chars; nothing is allocated per statement on the common paths (v, f, disc).
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "reader_internal.hpp"
#include "text_scan.hpp"

namespace ararat::io {
namespace detail {
namespace {

constexpr const char* kKeywords[] = {"mtllib",
                                     "usemtl",
                                     "v",
                                     "f",
                                     "fo",
                                     "!{",
                                     "!}",
                                     "g",
                                     "#define",
                                     "clone",
                                     "sph",
                                     "cyl",
                                     "ccyl",
                                     "disc",
                                     "disk",
                                     "ell",
                                     "spheroid",
                                     "plane",
                                     "dem",
                                     "!n",
                                     "!local",
                                     "#include",
                                     "transformation_matrix",
                                     "vn",
                                     "vt",
                                     "vp",
                                     "o",
                                     "s",
                                     "l",
                                     "p"};
constexpr const char* kCloneOps[] = {"Rx", "Ry", "Rz", "Transform"};
constexpr const char* kTransformOps[] = {"scale",
                                         "translate",
                                         "rotate_about_x_axis",
                                         "rotate_about_y_axis",
                                         "rotate_about_z_axis",
                                         "scale_differential",
                                         "transformation_matrix",
                                         "scale_fix_point",
                                         "scale_differential_fix_point",
                                         "rotate_about_x_axis_fix_point",
                                         "rotate_about_y_axis_fix_point",
                                         "rotate_about_z_axis_fix_point",
                                         "rotate_about_arbitrary_axis"};
constexpr const char* kDemOptions[] = {"-filename", "-extent", "-origin", "-v", "-fill"};
constexpr std::size_t kMaxIncludeDepth = 64;

/// One file being read (the top object file or an #include).
struct FileCtx {
    std::uint32_t file = 0;  ///< index into SceneDescription::files
    std::string display;     ///< name in messages
    std::string dir;         ///< folder for relative paths ("" = current directory)
    std::uint32_t line = 0;
    std::size_t box_base = 0;  ///< open boxes when this file started (its own must balance)
    // plain-OBJ statements ignored in this file (one warning each)
    bool warned_vn = false, warned_vt = false, warned_vp = false, warned_o = false,
         warned_s = false, warned_l = false, warned_p = false, warned_vextra = false;
};

struct OpenBox {
    std::uint32_t group;
    std::uint32_t saved_material;
};

Transform rotation_about(Vec3d axis, double deg) {
    // Rodrigues' formula for a right-handed rotation about the unit axis.
    const Vec3d a = normalize(axis);
    const double c = std::cos(radians(deg)), s = std::sin(radians(deg)), k = 1 - c;
    return Transform::from_matrix(
        {c + a.x * a.x * k, a.x * a.y * k - a.z * s, a.x * a.z * k + a.y * s,
         a.y * a.x * k + a.z * s, c + a.y * a.y * k, a.y * a.z * k - a.x * s,
         a.z * a.x * k - a.y * s, a.z * a.y * k + a.x * s, c + a.z * a.z * k});
}

/// M about a fixed point p: translate(p) * M * translate(-p).
Transform about_point(const Transform& m, Vec3d p) {
    return Transform::translate(p) * m * Transform::translate(-p);
}

class SceneParser {
public:
    SceneParser(const ReadOptions& opt) : opt_(opt), matlib_dir_(matlib_folder(opt.matlib_env)) {
        ensure_builtins(d_);
        open_.push_back(1);  // the root group is always open
    }

    /// Loads the job's libraries (after the object file is registered as files[0]).
    void load_job_libraries() {
        for (const std::string& lib : opt_.material_libraries) {
            std::string tried;
            std::vector<std::string> bases{std::string()};
            if (!matlib_dir_.empty()) bases.push_back(matlib_dir_);
            const std::string r = resolve_file(lib, bases, &tried);
            if (r.empty())
                throw IoError(lib, 0, "material library not found (looked for " + tried + ")");
            load_matlib_file(d_, r, matlib_dir_, {}, 0);
        }
    }

    /// Registers the top file (files[0]) before anything else is read.
    std::uint32_t register_top(const std::string& display) {
        d_.files.insert(d_.files.begin(), display);  // ensure_builtins added no files
        d_.groups[0].loc = {0, 0};
        return 0;
    }

    void parse_top(std::string_view text, const std::string& display, const std::string& dir) {
        top_dir_ = dir;
        FileCtx ctx;
        ctx.file = 0;
        ctx.display = display;
        ctx.dir = dir;
        std::error_code ec;
        if (!display.empty() && std::filesystem::exists(display, ec))
            include_stack_.push_back(std::filesystem::weakly_canonical(display, ec).string());
        parse(text, ctx);
    }

    SceneDescription finish() {
        if (!d_.vertex_normals.empty()) d_.vertex_normals.resize(d_.vertices.size(), nan3());
        if (!d_.vertex_uv.empty()) d_.vertex_uv.resize(d_.vertices.size(), nan2());
        if (opt_.require_materials) check_surface_materials(d_);
        d_.vertices.shrink_to_fit();
        for_each_primitive_list(d_, [](auto& list) { list.shrink_to_fit(); });
        d_.groups.shrink_to_fit();  // a box per leaf: as many groups as leaves
        for (auto& g : d_.groups) g.children.shrink_to_fit();
        d_.clones.shrink_to_fit();
        d_.vertex_normals.shrink_to_fit();
        d_.vertex_uv.shrink_to_fit();
        return std::move(d_);
    }

private:
    static Vec3d nan3() {
        const double n = std::numeric_limits<double>::quiet_NaN();
        return {n, n, n};
    }
    static Vec2d nan2() {
        const double n = std::numeric_limits<double>::quiet_NaN();
        return {n, n};
    }

    [[noreturn]] void fail(const FileCtx& c, const std::string& msg) const {
        throw ParseError(c.display, int(c.line), msg);
    }
    void warn(const FileCtx& c, const std::string& msg) {
        add_warning(d_, c.display + ":" + std::to_string(c.line) + ": " + msg);
    }
    SourceLoc here(const FileCtx& c) const { return {c.file, c.line}; }

    // ---- token helpers ----
    std::string_view need(const FileCtx& c, Tokens& tk, const char* what, const char* syntax) {
        std::string_view t;
        if (!tk.next(t)) fail(c, std::string("missing ") + what + " (syntax: " + syntax + ")");
        return t;
    }
    double number(const FileCtx& c, Tokens& tk, const char* what, const char* syntax) {
        const std::string_view t = need(c, tk, what, syntax);
        double v;
        if (!parse_double(t, v)) fail(c, std::string(what) + " is not a finite number: " + show(t));
        return v;
    }
    double radius(const FileCtx& c, Tokens& tk, const char* syntax) {
        const double r = number(c, tk, "radius", syntax);
        if (!(r > 0)) fail(c, "radius must be positive, got " + std::to_string(r));
        return r;
    }
    void end(const FileCtx& c, Tokens& tk, const char* syntax) {
        std::string_view t;
        if (tk.next(t)) fail(c, "unexpected " + show(t) + " (syntax: " + syntax + ")");
    }
    /// 1-based absolute or negative relative vertex index -> 0-based, checked.
    std::uint32_t resolve_index(const FileCtx& c, std::string_view t, const char* what) {
        std::int64_t k;
        if (!parse_int(t, k))
            fail(c, std::string(what) + " is not an integer vertex index: " + show(t));
        const std::int64_t n = std::int64_t(d_.vertices.size());
        if (k == 0)
            fail(c,
                 std::string(what) + ": vertex index 0 is invalid (1-based; negative = relative)");
        if (k > 0) {
            if (k > n)
                fail(c, std::string(what) + ": vertex index " + std::to_string(k) +
                            " out of range (" + std::to_string(n) + " vertices so far)");
            return std::uint32_t(k - 1);
        }
        if (k < -n)  // not -k > n: -INT64_MIN overflows
            fail(c, std::string(what) + ": relative vertex index " + std::to_string(k) +
                        " reaches before the first vertex (" + std::to_string(n) +
                        " vertices so far)");
        return std::uint32_t(n + k);
    }
    std::uint32_t index(const FileCtx& c, Tokens& tk, const char* what, const char* syntax) {
        return resolve_index(c, need(c, tk, what, syntax), what);
    }

    PrimTag tag(const FileCtx& c) {
        if (material_ == kNone) {
            if (!warned_default_material_)
                warn(c,
                     "no 'usemtl' in effect (none yet, or none at this box level): the primitive "
                     "gets the built-in WHITE (reflectance 1)");
            warned_default_material_ = true;
            return {0, group_};
        }
        return {material_, group_};
    }

    // ---- the statement loop ----
    void parse(std::string_view text, FileCtx& c) {
        reject_binary(text, c.display);
        c.box_base = boxes_.size();
        LineScanner lines(text);
        std::string_view line;
        while (lines.next(line)) {
            c.line = lines.line_number();
            std::size_t i = 0;
            while (i < line.size() && is_blank(line[i])) ++i;
            if (i == line.size()) continue;
            std::string_view body = line.substr(i);
            if (body[0] == '#') {
                // `#define` and `#include` are statements; any other '#' starts a comment.
                auto directive = [&](std::string_view kw) {
                    return body.size() >= kw.size() && body.substr(0, kw.size()) == kw &&
                           (body.size() == kw.size() || is_blank(body[kw.size()]) ||
                            body[kw.size()] == '#');
                };
                if (directive("#define")) {
                    Tokens tk{strip_comment(body.substr(7))};
                    end(c, tk, "#define");
                    define_group(c);
                } else if (directive("#include")) {
                    Tokens tk{strip_comment(body.substr(8))};
                    include(c, tk);
                }
                continue;
            }
            Tokens tk{strip_comment(body)};
            std::string_view kw;
            if (!tk.next(kw)) continue;
            statement(c, kw, tk);
        }
        if (boxes_.size() > c.box_base) {
            const GroupDesc& g = d_.groups[boxes_.back().group];
            throw ParseError(d_.files[g.loc.file], int(g.loc.line),
                             "unterminated group: '!{' without a matching '!}' in this file");
        }
    }

    void statement(FileCtx& c, std::string_view kw, Tokens& tk) {
        // most frequent first
        if (kw == "v") return vertex(c, tk);
        if (kw == "f" || kw == "fo") return face(c, tk);
        if (kw == "disc" || kw == "disk") {
            const char* syn = "disc c n r";
            const std::uint32_t ce = index(c, tk, "centre", syn), n = index(c, tk, "normal", syn);
            const double r = radius(c, tk, syn);
            end(c, tk, syn);
            if (length_squared(d_.vertices[n]) == 0)
                fail(c, "disc normal vertex is the zero vector");
            d_.discs.push_back({ce, n, r, tag(c)});
            return;
        }
        if (kw == "!{") {
            end(c, tk, "!{ on its own line");
            GroupDesc g;
            g.parent = group_;
            g.loc = here(c);
            const auto gi = std::uint32_t(d_.groups.size());
            d_.groups.push_back(std::move(g));
            d_.groups[group_].children.push_back(gi);
            open_.push_back(1);
            boxes_.push_back({gi, material_});
            group_ = gi;
            return;
        }
        if (kw == "!}") {
            end(c, tk, "!} on its own line");
            if (boxes_.size() <= c.box_base) fail(c, "unmatched '!}' (no open '!{' in this file)");
            const OpenBox b = boxes_.back();
            boxes_.pop_back();
            open_[b.group] = 0;
            material_ = b.saved_material;  // a usemtl inside the box ends here
            group_ = d_.groups[b.group].parent;
            return;
        }
        if (kw == "usemtl") return usemtl(c, tk);
        if (kw == "g") return name_group(c, tk);
        if (kw == "clone") return clone(c, tk);
        if (kw == "sph") {
            const char* syn = "sph c r";
            const std::uint32_t ce = index(c, tk, "centre", syn);
            const double r = radius(c, tk, syn);
            end(c, tk, syn);
            d_.spheres.push_back({ce, r, tag(c)});
            return;
        }
        if (kw == "cyl" || kw == "ccyl") {
            const char* syn = kw == "cyl" ? "cyl b t r" : "ccyl b t r";
            const std::uint32_t b = index(c, tk, "base", syn), t = index(c, tk, "top", syn);
            const double r = radius(c, tk, syn);
            end(c, tk, syn);
            if (d_.vertices[b] == d_.vertices[t])
                fail(c, "cylinder base and top are the same point");
            d_.cylinders.push_back({b, t, r, kw == "ccyl", tag(c)});
            return;
        }
        if (kw == "ell") {
            const char* syn = "ell b ax ay az";
            const std::uint32_t b = index(c, tk, "base", syn);
            Vec3d a;
            for (int i = 0; i < 3; ++i) {
                a[std::size_t(i)] = number(c, tk, "semi-axis", syn);
                if (!(a[std::size_t(i)] > 0)) fail(c, "ellipsoid semi-axes must be positive");
            }
            end(c, tk, syn);
            d_.ellipsoids.push_back({b, a, tag(c)});
            return;
        }
        if (kw == "spheroid") {
            const char* syn = "spheroid b t r";
            const std::uint32_t b = index(c, tk, "base", syn), t = index(c, tk, "tip", syn);
            const double r = radius(c, tk, syn);
            end(c, tk, syn);
            if (d_.vertices[b] == d_.vertices[t])
                fail(c, "spheroid base and tip are the same point");
            d_.spheroids.push_back({b, t, r, tag(c)});
            return;
        }
        if (kw == "plane") {
            const char* syn = "plane n p";
            const std::uint32_t n = index(c, tk, "normal", syn), p = index(c, tk, "point", syn);
            end(c, tk, syn);
            if (length_squared(d_.vertices[n]) == 0)
                fail(c, "plane normal vertex is the zero vector");
            d_.planes.push_back({n, p, tag(c)});
            return;
        }
        if (kw == "!n") {
            const char* syn = "!n idx nx ny nz";
            const std::uint32_t v = index(c, tk, "vertex", syn);
            Vec3d n;
            for (int i = 0; i < 3; ++i) n[std::size_t(i)] = number(c, tk, "normal component", syn);
            end(c, tk, syn);
            if (length_squared(n) == 0) fail(c, "vertex normal is the zero vector");
            if (d_.vertex_normals.size() < d_.vertices.size())
                d_.vertex_normals.resize(d_.vertices.size(), nan3());
            d_.vertex_normals[v] = normalize(n);
            return;
        }
        if (kw == "!local") {
            const char* syn = "!local idx u v";
            const std::uint32_t v = index(c, tk, "vertex", syn);
            const double u = number(c, tk, "u", syn), w = number(c, tk, "v", syn);
            end(c, tk, syn);
            if (d_.vertex_uv.size() < d_.vertices.size())
                d_.vertex_uv.resize(d_.vertices.size(), nan2());
            d_.vertex_uv[v] = {u, w};
            return;
        }
        if (kw == "transformation_matrix") return transformation(c, tk);
        if (kw == "mtllib") return mtllib(c, tk);
        if (kw == "dem") return dem(c, tk);
        // plain OBJ: accepted and ignored
        if (kw == "vn") return ignored(c, c.warned_vn, "vn (vertex normals; use '!n')");
        if (kw == "vt") return ignored(c, c.warned_vt, "vt (texture coordinates; use '!local')");
        if (kw == "vp") return ignored(c, c.warned_vp, "vp (parameter-space vertices)");
        if (kw == "o") return ignored(c, c.warned_o, "o (object names)");
        if (kw == "s") return ignored(c, c.warned_s, "s (smoothing groups)");
        if (kw == "l") return ignored(c, c.warned_l, "l (lines have no area)");
        if (kw == "p") return ignored(c, c.warned_p, "p (points have no area)");
        if (kw == "vsph" || kw == "vcyl" || kw == "vell" || kw == "vspheroid")
            fail(c, "'" + std::string(kw) +
                        "' (volumetric foliage) is not supported; refusing to drop it silently");
        if (kw == "blp")
            fail(c, "'blp' (bilinear patch) is not supported; refusing to drop it silently");
        fail(c, "unknown keyword " + show(kw) + did_you_mean(kw, kKeywords));
    }

    void ignored(const FileCtx& c, bool& flag, const char* what) {
        if (!flag) warn(c, std::string("plain-OBJ statement ignored in this file: ") + what);
        flag = true;
    }

    void vertex(FileCtx& c, Tokens& tk) {
        const char* syn = "v x y z";
        Vec3d p;
        p.x = number(c, tk, "x", syn);
        p.y = number(c, tk, "y", syn);
        p.z = number(c, tk, "z", syn);
        if (!tk.empty()) {
            // plain OBJ: `v x y z w` or `v x y z r g b [a]`; extra values must still be numbers
            std::string_view t;
            std::size_t extra = 0;
            while (tk.next(t)) {
                double dummy;
                if (!parse_double(t, dummy))
                    fail(c, "unexpected " + show(t) + " (syntax: v x y z)");
                ++extra;
            }
            if (extra != 1 && extra != 3 && extra != 4)
                fail(c, "v takes 3 coordinates (plain OBJ: 4 with w, or 6/7 with colour), got " +
                            std::to_string(3 + extra));
            if (!c.warned_vextra) warn(c, "values after 'v x y z' ignored (w or vertex colour)");
            c.warned_vextra = true;
        }
        if (d_.vertices.size() >= std::size_t(std::numeric_limits<std::uint32_t>::max() - 1))
            fail(c, "too many vertices (more than 2^32 - 2)");
        d_.vertices.push_back(p);
    }

    void face(FileCtx& c, Tokens& tk) {
        face_.clear();
        std::string_view t;
        while (tk.next(t)) {
            // `i`, `i/t`, `i/t/n`, `i//n`: only i is used; t and n must be integers or empty
            const std::size_t s1 = t.find('/');
            if (s1 != std::string_view::npos) {
                std::string_view rest = t.substr(s1 + 1);
                const std::size_t s2 = rest.find('/');
                std::string_view tex = rest.substr(0, s2), nrm = s2 == std::string_view::npos
                                                                     ? std::string_view()
                                                                     : rest.substr(s2 + 1);
                std::int64_t dummy;
                if ((s2 == std::string_view::npos && tex.empty()) ||
                    (!tex.empty() && !parse_int(tex, dummy)) ||
                    (s2 != std::string_view::npos && !parse_int(nrm, dummy)))
                    fail(c, "bad face vertex " + show(t) + " (forms: i, i/t, i/t/n, i//n)");
                t = t.substr(0, s1);
            }
            face_.push_back(resolve_index(c, t, "face"));
        }
        if (face_.size() < 3)
            fail(c, "a face needs at least 3 vertices, got " + std::to_string(face_.size()));
        const PrimTag pt = tag(c);
        std::size_t kept = 0;
        // fan triangulation: (0, i, i+1); every triangle kept unless degenerate
        for (std::size_t i = 1; i + 1 < face_.size(); ++i) {
            const std::uint32_t a = face_[0], b = face_[i], e = face_[i + 1];
            const Vec3d u = d_.vertices[b] - d_.vertices[a], w = d_.vertices[e] - d_.vertices[a];
            const double cr = length(cross(u, w));
            if (!std::isfinite(cr))
                fail(c, "triangle too large: its edge products overflow double precision");
            if (!(cr > 1e-12 * length(u) * length(w))) {
                if (face_.size() == 3)
                    fail(c, "zero-area triangle (collinear or repeated vertices)");
                warn(c, "degenerate triangle " + std::to_string(i) + " of a " +
                            std::to_string(face_.size()) + "-gon dropped");
                continue;
            }
            d_.triangles.push_back({{a, b, e}, pt});
            ++kept;
        }
        if (kept == 0) fail(c, "zero-area polygon (all its triangles are degenerate)");
    }

    void usemtl(FileCtx& c, Tokens& tk) {
        const std::string_view name = need(c, tk, "material name", "usemtl NAME");
        end(c, tk, "usemtl NAME");
        std::uint32_t k = mats_.find(d_, name);
        if (k == kNone) {
            if (opt_.require_materials) {
                std::vector<std::string> names;
                for (const auto& m : d_.materials) names.push_back(m.name);
                fail(c, "undefined material " + show(name) + did_you_mean(name, names) +
                            " (define it in a material library: mtllib, or the job's materials)");
            }
            MaterialDesc m;
            m.name = std::string(name);
            m.defined = false;
            m.loc = here(c);
            d_.materials.push_back(std::move(m));
            k = std::uint32_t(d_.materials.size() - 1);
        }
        material_ = k;
    }

    void name_group(FileCtx& c, Tokens& tk) {
        std::string_view name;
        if (!tk.next(name)) return warn(c, "'g' without a name ignored");
        if (!tk.empty())
            warn(c, "'g' with several names: the group is named '" + std::string(name) + "'");
        GroupDesc& g = d_.groups[group_];
        if (!g.name.empty() && g.name != name)
            warn(c, "group '" + g.name + "' renamed to '" + std::string(name) + "'");
        g.name = std::string(name);
        const auto [it, fresh] = group_by_name_.emplace(g.name, group_);
        if (!fresh && it->second != group_)
            warn(c, "group name '" + g.name + "' already used by the group at " +
                        d_.location(d_.groups[it->second].loc) + "; clones of '" + g.name +
                        "' refer to that one");
    }

    void define_group(FileCtx& c) {
        if (group_ == 0)
            warn(c, "'#define' outside any '!{ !}' box: nothing at the top level is rendered");
        d_.groups[group_].is_definition = true;
    }

    void clone(FileCtx& c, Tokens& tk) {
        const char* syn = "clone tx ty tz [Rx a] [Ry a] [Rz a] [Transform m00 .. m22] [a] NAME";
        Vec3d t;
        t.x = number(c, tk, "tx", syn);
        t.y = number(c, tk, "ty", syn);
        t.z = number(c, tk, "tz", syn);
        args_.clear();
        std::string_view a;
        while (tk.next(a)) args_.push_back(a);
        if (args_.empty()) fail(c, std::string("missing group name (syntax: ") + syn + ")");
        const std::string_view name = args_.back();
        Transform m;  // rotations in the order written: each new one applies after the others
        for (std::size_t i = 0; i + 1 < args_.size(); ++i) {
            const std::string_view op = args_[i];
            auto num = [&](const char* what) {
                if (i + 2 >= args_.size())
                    fail(c, std::string("missing ") + what + " after '" + std::string(op) +
                                "' (the last word is the group name)");
                double v;
                if (!parse_double(args_[++i], v))
                    fail(c, std::string(what) + " is not a finite number: " + show(args_[i]));
                return v;
            };
            double v;
            if (op == "Rx" || op == "Ry" || op == "Rz") {
                m = Transform::rotate_axis(op[1] - 'x', num("angle")) * m;
            } else if (op == "Transform") {
                std::array<double, 9> r;
                for (double& e : r) e = num("matrix element");
                m = Transform::from_matrix(r) * m;
            } else if (parse_double(op, v)) {
                m = Transform::rotate_axis(2, v) * m;  // legacy bare z-rotation
            } else {
                fail(c, "unexpected " + show(op) + " in clone (syntax: " + syn + ")" +
                            did_you_mean(op, kCloneOps));
            }
        }
        const double det = m.determinant();
        if (!(std::abs(det) > 1e-300) || !std::isfinite(det))
            fail(c, "clone Transform is singular");
        const auto it = group_by_name_.find(std::string(name));
        if (it == group_by_name_.end()) {
            std::vector<std::string> names;
            for (const auto& kv : group_by_name_) names.push_back(kv.first);
            fail(c, "undefined group " + show(name) +
                        " (a clone must follow the group's '!{ g NAME ... !}')" +
                        did_you_mean(name, names));
        }
        const std::uint32_t target = it->second;
        if (open_[target])
            fail(c, "clone recursion: group '" + std::string(name) +
                        "' contains this clone of itself (directly or through nested boxes)");
        d_.clones.push_back({target, group_, Transform::translate(t) * m, here(c)});
    }

    void transformation(FileCtx& c, Tokens& tk) {
        const char* syn =
            "transformation_matrix scale s | translate tx ty tz | rotate_about_{x,y,z}_axis deg | "
            "scale_differential sx sy sz | m00 m10 m20 m01 m11 m21 m02 m12 m22 tx ty tz";
        std::string_view op = need(c, tk, "operation", syn);
        auto num = [&](const char* what) { return number(c, tk, what, syn); };
        auto vec = [&](const char* what) {
            Vec3d v;
            v.x = num(what);
            v.y = num(what);
            v.z = num(what);
            return v;
        };
        double first;
        Transform m;
        if (op == "transformation_matrix") op = need(c, tk, "matrix", syn);  // legacy spelling
        if (parse_double(op, first)) {
            // 12 numbers: the 3x3 by columns, then the translation
            double e[12];
            e[0] = first;
            for (int i = 1; i < 12; ++i) e[i] = num("matrix element");
            m = Transform::from_matrix({e[0], e[3], e[6], e[1], e[4], e[7], e[2], e[5], e[8]},
                                       {e[9], e[10], e[11]});
        } else if (op == "scale") {
            const double s = num("scale");
            m = Transform::scale({s, s, s});
        } else if (op == "translate") {
            m = Transform::translate(vec("translation"));
        } else if (op == "rotate_about_x_axis" || op == "rotate_about_y_axis" ||
                   op == "rotate_about_z_axis") {
            m = Transform::rotate_axis(op[13] - 'x', num("angle"));
        } else if (op == "scale_differential") {
            m = Transform::scale(vec("scale"));
        } else if (op == "scale_fix_point") {
            const double s = num("scale");
            m = about_point(Transform::scale({s, s, s}), vec("fix point"));
        } else if (op == "scale_differential_fix_point") {
            const Vec3d s = vec("scale");
            m = about_point(Transform::scale(s), vec("fix point"));
        } else if (op == "rotate_about_x_axis_fix_point" || op == "rotate_about_y_axis_fix_point" ||
                   op == "rotate_about_z_axis_fix_point") {
            const double a = num("angle");
            m = about_point(Transform::rotate_axis(op[13] - 'x', a), vec("fix point"));
        } else if (op == "rotate_about_arbitrary_axis") {
            const Vec3d axis = vec("axis");
            const double a = num("angle");
            if (length_squared(axis) == 0) fail(c, "rotation axis is the zero vector");
            m = about_point(rotation_about(axis, a), vec("fix point"));
        } else {
            fail(c, "unknown transformation " + show(op) + did_you_mean(op, kTransformOps));
        }
        end(c, tk, syn);
        GroupDesc& g = d_.groups[group_];
        const Transform composed = m * g.transform;
        const double det = composed.determinant();
        if (!(std::abs(det) > 1e-300) || !std::isfinite(det))
            fail(c, "singular transformation (determinant 0)");
        g.transform = composed;
    }

    std::vector<std::string> bases_for(const FileCtx& c) const {
        std::vector<std::string> b{c.dir};
        if (top_dir_ != c.dir) b.push_back(top_dir_);
        if (!matlib_dir_.empty()) b.push_back(matlib_dir_);
        return b;
    }

    void mtllib(FileCtx& c, Tokens& tk) {
        std::string_view name;
        if (!tk.next(name)) fail(c, "missing file name (syntax: mtllib FILE)");
        do {  // plain OBJ allows several files on one line
            std::string tried;
            const std::string r = resolve_file(name, bases_for(c), &tried);
            if (r.empty())
                throw IoError(
                    c.display, int(c.line),
                    "material library " + show(name) + " not found (looked for " + tried + ")");
            load_matlib_file(d_, r, matlib_dir_, c.display, int(c.line));
        } while (tk.next(name));
    }

    void include(FileCtx& c, Tokens& tk) {
        const std::string_view name = need(c, tk, "file name", "#include FILE");
        end(c, tk, "#include FILE");
        std::string tried;
        const std::string r = resolve_file(name, {c.dir, std::string()}, &tried);
        if (r.empty())
            throw IoError(c.display, int(c.line),
                          "included file " + show(name) + " not found (looked for " + tried + ")");
        std::error_code ec;
        const std::string canon = std::filesystem::weakly_canonical(r, ec).string();
        if (std::find(include_stack_.begin(), include_stack_.end(), canon) != include_stack_.end())
            fail(c, "recursive #include of '" + r + "'");
        if (include_stack_.size() >= kMaxIncludeDepth) fail(c, "#include nested too deeply");
        const std::string text = read_whole_file(r, c.display, int(c.line));
        FileCtx sub;
        sub.file = add_file(d_, r);
        sub.display = r;
        sub.dir = folder_of(r);
        include_stack_.push_back(canon);
        parse(text, sub);
        include_stack_.pop_back();
    }

    void dem(FileCtx& c, Tokens& tk) {
        const char* syn = "dem -filename FILE [-extent ex ey] [-origin x y [z]] [-v s] [-fill h]";
        DemDesc dm;
        bool have_file = false, have_extent = false, have_origin = false, have_v = false, have_fill = false;
        std::string_view t;
        auto once = [&](bool& flag, std::string_view opt) {
            if (flag) fail(c, "dem option '" + std::string(opt) + "' given twice");
            flag = true;
        };
        std::string file;
        while (tk.next(t)) {
            if (t == "-filename") {
                once(have_file, t);
                file = std::string(need(c, tk, "file name", syn));
            } else if (t == "-extent") {
                once(have_extent, t);
                dm.extent_x = number(c, tk, "extent", syn);
                dm.extent_y = number(c, tk, "extent", syn);
                if (!(dm.extent_x > 0 && dm.extent_y > 0)) fail(c, "dem extent must be positive");
            } else if (t == "-origin") {
                once(have_origin, t);
                dm.origin_given = true;
                dm.origin.x = number(c, tk, "origin", syn);
                dm.origin.y = number(c, tk, "origin", syn);
                Tokens peek = tk;
                std::string_view z;
                double zv;
                if (peek.next(z) && parse_double(z, zv)) {
                    dm.origin.z = zv;
                    tk = peek;
                }
            } else if (t == "-v") {
                once(have_v, t);
                dm.vertical_scale = number(c, tk, "vertical scale", syn);
                if (dm.vertical_scale == 0) fail(c, "dem vertical scale must not be 0");
            } else if (t == "-fill") {
                once(have_fill, t);
                dm.fill = number(c, tk, "fill height", syn);
                if (!std::isfinite(dm.fill)) fail(c, "dem fill height must be finite");
            } else {
                fail(c, "unknown dem option " + show(t) + " (syntax: " + syn + ")" +
                            did_you_mean(t, kDemOptions));
            }
        }
        if (!have_file) fail(c, std::string("dem needs -filename (syntax: ") + syn + ")");
        std::string tried;
        dm.filename = resolve_file(file, bases_for(c), &tried);
        if (dm.filename.empty())
            throw IoError(c.display, int(c.line),
                          "dem file " + show(file) + " not found (looked for " + tried + ")");
        dm.tag = tag(c);
        dm.loc = here(c);
        d_.dems.push_back(std::move(dm));
    }

    SceneDescription d_;
    ReadOptions opt_;
    std::string matlib_dir_, top_dir_;
    MaterialIndex mats_;
    std::unordered_map<std::string, std::uint32_t> group_by_name_;
    std::vector<OpenBox> boxes_;
    std::vector<char> open_;  ///< per group: its box is still open
    std::vector<std::string> include_stack_;
    std::uint32_t group_ = 0, material_ = kNone;
    bool warned_default_material_ = false;
    std::vector<std::uint32_t> face_;
    std::vector<std::string_view> args_;
};

}  // namespace
}  // namespace detail

SceneDescription read_scene(const std::string& path, const ReadOptions& options) {
    detail::SceneParser p(options);
    const std::string text = detail::read_whole_file(path, path, 0);
    p.register_top(path);
    p.load_job_libraries();
    p.parse_top(text, path, detail::folder_of(path));
    return p.finish();
}

SceneDescription parse_scene_text(std::string_view text, const std::string& display_name,
                                  const ReadOptions& options) {
    detail::SceneParser p(options);
    p.register_top(display_name);
    p.load_job_libraries();
    p.parse_top(text, display_name, std::string());
    return p.finish();
}

std::vector<char> materials_used_by_primitives(const SceneDescription& d) {
    const std::size_t nm = d.materials.size();
    std::vector<char> used(nm, 0);
    const std::vector<char> rendered = rendered_groups(d);
    auto mark = [&](const PrimTag& t) {
        if (t.material < nm && t.group < rendered.size() && rendered[t.group]) used[t.material] = 1;
    };
    for_each_primitive_list(d, [&](const auto& list) {
        for (const auto& p : list) mark(p.tag);
    });
    return used;
}

void check_surface_materials(const SceneDescription& d) {
    const std::size_t nm = d.materials.size();
    auto where = [&](const MaterialDesc& m) {
        const std::string loc = m.loc.file < d.files.size() ? d.files[m.loc.file] : std::string();
        return loc;
    };
    // Materials reached through mixes, bump maps and material maps are used too.
    const std::vector<char> used = reachable_materials(d, materials_used_by_primitives(d));
    for (std::size_t k = 0; k < nm; ++k) {
        if (!used[k]) continue;
        const MaterialDesc& m = d.materials[k];
        if (!m.defined)
            throw ParseError(
                where(m), int(m.loc.line),
                "material '" + m.name + "' is used but not defined in any material library");
        for (const auto& [dn, name] : m.dn_materials) {
            const std::uint32_t j = find_material(d, name);
            if (j == kNone || !d.materials[j].defined)
                throw ParseError(where(m), int(m.loc.line),
                                 "material map '" + m.name + "': DN " + std::to_string(dn) +
                                     " names undefined material '" + name + "'");
        }
    }
    for (std::size_t k = 0; k < nm; ++k) {
        if (!used[k]) continue;
        const MaterialDesc& m = d.materials[k];
        if (m.kind != MaterialDesc::Kind::srm) continue;
        auto check = [&](const Tabulated& t, const char* what) {
            for (std::size_t i = 0; i < t.y.size(); ++i)
                if (!(t.y[i] >= 0.0 && t.y[i] <= 1.0))
                    throw ParseError(where(m), int(m.loc.line),
                                     "material '" + m.name + "' is used by surfaces but its " +
                                         what + " " + std::to_string(t.y[i]) +
                                         (t.x.size() > 1 ? " at " + std::to_string(t.x[i]) + " nm"
                                                         : std::string()) +
                                         " is outside [0, 1]");
        };
        check(m.reflectance, "reflectance");
        check(m.transmittance, "transmittance");
        if (m.transmittance.x.empty()) continue;
        // rho + tau <= 1 at every tabulated wavelength of either spectrum (linear interpolation)
        auto sum_ok = [&](double x) {
            const double s = m.reflectance(x) + m.transmittance(x);
            if (s > 1.0 + 1e-12)
                throw ParseError(where(m), int(m.loc.line),
                                 "material '" + m.name + "': reflectance + transmittance = " +
                                     std::to_string(s) + " > 1 at " + std::to_string(x) + " nm");
        };
        for (double x : m.reflectance.x) sum_ok(x);
        for (double x : m.transmittance.x) sum_ok(x);
    }
}

}  // namespace ararat::io
