// Material library reader (docs/scene-format.md): srm, transparent, mix, rpv (both forms), vpd,
// matmap, bump, ground; plus a minimal Wavefront MTL reading for plain OBJ files (newmtl / Kd).
#include <cstdio>
#include <algorithm>
#include <cmath>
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

constexpr const char* kMatlibKeywords[] = {"srm", "transparent", "mix",  "rpv",   "vpd",
                                           "matmap", "bump",     "ground", "newmtl", "srmmap"};
constexpr const char* kMtlIgnored[] = {
    "Ka",       "Ks",    "Ke",     "Ns",     "Ni",     "d",         "Tr",
    "Tf",       "illum", "map_Ka", "map_Kd", "map_Ks", "map_Ns",    "map_d",
    "map_bump", "bump",  "disp",   "decal",  "refl",   "sharpness", "Pr",
    "Pm",       "Ps",    "Pc",     "Pcr",    "aniso",  "anisor",    "norm"};

Tabulated constant_table(double v) { return Tabulated{{0.0}, {v}}; }

struct SpectrumFile {
    Tabulated refl, trans;
    bool has_trans = false;
};

/// Rows `wavelength reflectance [transmittance]`, `#` comments and blank lines allowed; every
/// row has the same number of columns; wavelengths strictly increase.
SpectrumFile read_spectrum(SceneDescription& d, const std::string& path,
                           const std::string& err_file, int err_line) {
    const std::string text = read_whole_file(path, err_file, err_line);
    reject_binary(text, path);
    add_file(d, path);
    SpectrumFile s;
    LineScanner lines(text);
    std::string_view line;
    std::size_t columns = 0;
    while (lines.next(line)) {
        Tokens tk{strip_comment(line)};
        std::string_view t;
        double v[3];
        std::size_t n = 0;
        while (tk.next(t)) {
            if (n == 3)
                throw ParseError(
                    path, int(lines.line_number()),
                    "spectrum rows are 'wavelength reflectance [transmittance]': too many columns");
            if (!parse_double(t, v[n]))
                throw ParseError(path, int(lines.line_number()), "not a number: " + show(t));
            ++n;
        }
        if (n == 0) continue;
        if (n == 1)
            throw ParseError(
                path, int(lines.line_number()),
                "spectrum rows are 'wavelength reflectance [transmittance]': one column");
        if (columns == 0) columns = n;
        if (n != columns)
            throw ParseError(path, int(lines.line_number()),
                             "row has " + std::to_string(n) + " columns, earlier rows " +
                                 std::to_string(columns));
        if (!s.refl.x.empty() && !(v[0] > s.refl.x.back()))
            throw ParseError(path, int(lines.line_number()), "wavelengths must increase");
        if (!(v[0] > 0))
            throw ParseError(path, int(lines.line_number()), "wavelength must be positive (nm)");
        s.refl.x.push_back(v[0]);
        s.refl.y.push_back(v[1]);
        if (n == 3) {
            s.trans.x.push_back(v[0]);
            s.trans.y.push_back(v[2]);
        }
    }
    if (s.refl.x.empty()) throw ParseError(path, 0, "spectrum file has no data rows");
    s.has_trans = columns == 3;
    return s;
}

class MatlibParser {
public:
    MatlibParser(SceneDescription& d, const std::string& display, const std::string& base_dir,
                 const std::string& matlib_dir)
        : d_(d), display_(display), base_dir_(base_dir), matlib_dir_(matlib_dir) {
        ensure_builtins(d_);
        file_ = add_file(d_, display);
        mtl_mode_ = display.size() >= 4 && [&] {
            std::string ext = display.substr(display.size() - 4);
            for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
            return ext == ".mtl";
        }();
    }

    void parse(std::string_view text) {
        reject_binary(text, display_);
        LineScanner lines(text);
        std::string_view line;
        while (lines.next(line)) {
            line_ = lines.line_number();
            Tokens tk{strip_comment(line)};
            std::string_view kw;
            if (!tk.next(kw)) continue;
            statement(kw, tk);
        }
    }

private:
    [[noreturn]] void fail(const std::string& msg) const {
        throw ParseError(display_, int(line_), msg);
    }
    void warn(const std::string& msg) {
        add_warning(d_, display_ + ":" + std::to_string(line_) + ": " + msg);
    }

    std::string_view need(Tokens& tk, const char* what) {
        std::string_view t;
        if (!tk.next(t)) fail(std::string("missing ") + what);
        return t;
    }
    double need_number(Tokens& tk, const char* what) {
        const std::string_view t = need(tk, what);
        double v;
        if (!parse_double(t, v)) fail(std::string(what) + " is not a finite number: " + show(t));
        return v;
    }
    void no_more(Tokens& tk, const char* syntax) {
        std::string_view t;
        if (tk.next(t)) fail("unexpected " + show(t) + " (syntax: " + syntax + ")");
    }
    std::string resolve(std::string_view name) {
        std::string tried;
        std::vector<std::string> bases{base_dir_};
        if (!matlib_dir_.empty()) bases.push_back(matlib_dir_);
        const std::string r = resolve_file(name, bases, &tried);
        if (r.empty())
            throw IoError(display_, int(line_),
                          "file " + show(name) + " not found (looked for " + tried + ")");
        return r;
    }

    /// A new material slot named `name`: fills an undefined placeholder of that name, or
    /// returns nullptr (with a warning) when the name is already defined.
    MaterialDesc* define(std::string_view name, MaterialDesc::Kind kind) {
        if (name.empty()) fail("missing material name");
        const std::uint32_t k = index_.find(d_, name);
        MaterialDesc* m;
        if (k != kNone) {
            if (d_.materials[k].defined) {
                warn("material '" + std::string(name) + "' already defined at " +
                     d_.location(d_.materials[k].loc) + "; the first definition is kept");
                return nullptr;
            }
            m = &d_.materials[k];
        } else {
            d_.materials.emplace_back();
            m = &d_.materials.back();
            m->name = std::string(name);
        }
        m->kind = kind;
        m->defined = true;
        m->loc = {file_, line_};
        return m;
    }

    /// An earlier, defined material used as a component / parameter carrier.
    std::uint32_t earlier(std::string_view name) {
        const std::uint32_t k = index_.find(d_, name);
        if (k == kNone || !d_.materials[k].defined) {
            std::vector<std::string> names;
            for (const auto& m : d_.materials) names.push_back(m.name);
            fail("undefined material " + show(name) + " (materials must be defined before use)" +
                 did_you_mean(name, names));
        }
        return k;
    }

    /// A `key=V|FILE` value (srm rho=/tau=, rpv rho0=/k=/theta=/rhoc=): a number (1-point
    /// table) or a spectrum file with one value column (a file with a transmittance column is
    /// ambiguous here and refused).
    Tabulated value_or_file(std::string_view key, std::string_view t) {
        double v;
        if (parse_double(t, v)) return constant_table(v);
        SpectrumFile s = read_spectrum(d_, resolve(t), display_, int(line_));
        if (s.has_trans)
            fail(std::string(key) + "=" + std::string(t) + ": the file has two value columns (reflectance and "
                 "transmittance), a key=FILE value takes one (for an srm from such a file write `srm NAME " +
                 std::string(t) + "`)");
        return std::move(s.refl);
    }

    static Tabulated scaled(Tabulated t, double w) {
        for (double& y : t.y) y *= w;
        return t;
    }

    void statement(std::string_view kw, Tokens& tk) {
        if (kw == "srm") return srm(tk);
        if (kw == "transparent") {
            const std::string_view name = need(tk, "material name");
            no_more(tk, "transparent NAME");
            define(name, MaterialDesc::Kind::transparent);
            return;
        }
        if (kw == "mix") return mix(tk);
        if (kw == "ground" && !mtl_mode_) return ground(tk);
        if (kw == "rpv") return rpv(tk);
        if (kw == "vpd") return vpd(tk);
        if (kw == "matmap") return matmap(tk);
        if (kw == "srmmap" && !mtl_mode_) return srmmap(tk);
        if (kw == "bump") {
            if (mtl_mode_) return mtl_ignored(kw);
            return bump(tk);
        }
        if (kw == "newmtl") return newmtl(tk);
        if (kw == "Kd") return kd(tk);
        if (std::find(std::begin(kMtlIgnored), std::end(kMtlIgnored), kw) !=
                std::end(kMtlIgnored) &&
            mtl_mode_)
            return mtl_ignored(kw);
        fail("unknown material-library keyword " + show(kw) + did_you_mean(kw, kMatlibKeywords));
    }

    /// `srm NAME FILE|VALUE [P_T]` (legacy: the optional number is the probability of sampling
    /// transmission, not a transmittance) or `srm NAME rho=V|FILE [tau=V|FILE] [pt=V]`.
    void srm(Tokens& tk) {
        const char* syntax = "srm NAME FILE|VALUE [P_T], or srm NAME rho=V|FILE [tau=V|FILE] [pt=P_T]";
        const std::string_view name = need(tk, (std::string("material name (syntax: ") + syntax + ")").c_str());
        const std::string_view src =
            need(tk, (std::string("reflectance file or value (syntax: ") + syntax + ")").c_str());
        if (src.rfind("rho=", 0) == 0) return srm_keyed(name, src, tk);
        double p_t = -1.0;
        std::string_view t;
        if (tk.next(t)) {
            if (!parse_double(t, p_t)) fail("P_T is not a number: " + show(t) + " (syntax: " + syntax + ")");
            if (p_t < 0 || p_t > 1)
                fail("P_T (probability of sampling transmission) must be in [0, 1]");
        }
        no_more(tk, syntax);
        MaterialDesc tmp;
        double v;
        if (parse_double(src, v)) {
            tmp.reflectance = constant_table(v);
        } else {
            SpectrumFile s = read_spectrum(d_, resolve(src), display_, int(line_));
            tmp.reflectance = std::move(s.refl);
            if (s.has_trans) tmp.transmittance = std::move(s.trans);
        }
        if (p_t > 0 && tmp.transmittance.x.empty())
            warn("material '" + std::string(name) + "': the number after the reflectance is P_T, the probability "
                 "of sampling transmission, not a transmittance; this material transmits nothing, so it is "
                 "ignored (for a reflectance and a transmittance write: srm " + std::string(name) +
                 " rho=" + std::string(src) + " tau=" + std::string(t) + ")");
        MaterialDesc* m = define(name, MaterialDesc::Kind::srm);
        if (!m) return;
        m->reflectance = std::move(tmp.reflectance);
        m->transmittance = std::move(tmp.transmittance);
        m->p_transmit = p_t;
    }
    /// `ground NAME [NAME ...]`: earlier materials whose surfaces are ground (light scattered
    /// once by them alone is single-uncollided), like infinite planes.
    void ground(Tokens& tk) {
        std::string_view t;
        if (!tk.next(t)) fail("missing material name (syntax: ground NAME [NAME ...])");
        do {
            d_.materials[earlier(t)].ground = true;
        } while (tk.next(t));
    }
    void srm_keyed(std::string_view name, std::string_view first, Tokens& tk) {
        MaterialDesc tmp;
        double p_t = -1.0;
        bool have_tau = false;
        std::string_view t = first;
        do {
            const auto eq = t.find('=');
            const std::string_view key = t.substr(0, eq == std::string_view::npos ? t.size() : eq);
            if (eq == std::string_view::npos || eq + 1 == t.size())
                fail("expected key=value, got " + show(t) + " (srm NAME rho=V|FILE [tau=V|FILE] [pt=P_T])");
            const std::string_view value = t.substr(eq + 1);
            if (key == "rho" && t.data() == first.data()) {
                tmp.reflectance = value_or_file(key, value);
            } else if (key == "tau" && !have_tau) {
                tmp.transmittance = value_or_file(key, value);
                have_tau = true;
            } else if (key == "pt" && p_t < 0) {
                if (!parse_double(value, p_t) || p_t < 0 || p_t > 1)
                    fail("pt (probability of sampling transmission) must be a number in [0, 1]");
            } else {
                fail("unexpected " + show(t) + " (srm NAME rho=V|FILE [tau=V|FILE] [pt=P_T], each once)");
            }
        } while (tk.next(t));
        MaterialDesc* m = define(name, MaterialDesc::Kind::srm);
        if (!m) return;
        m->reflectance = std::move(tmp.reflectance);
        m->transmittance = std::move(tmp.transmittance);
        m->p_transmit = p_t;
    }

    void mix(Tokens& tk) {
        const std::string_view name = need(tk, "material name (syntax: mix NAME m1 w1 m2 w2 ...)");
        std::vector<std::uint32_t> comps;
        std::vector<double> weights;
        std::string_view t;
        double sum = 0;
        while (tk.next(t)) {
            comps.push_back(earlier(t));
            const double w = need_number(tk, "mix weight");
            if (w < 0) fail("mix weights must not be negative");
            weights.push_back(w);
            sum += w;
        }
        if (comps.empty()) fail("mix needs at least one 'material weight' pair");
        if (!(sum > 0)) fail("mix weights sum to zero");
        MaterialDesc* m = define(name, MaterialDesc::Kind::mix);
        if (!m) return;
        m->components = std::move(comps);
        m->weights = std::move(weights);
    }

    void rpv(Tokens& tk) {
        const std::string_view name =
            need(tk, "material name (syntax: rpv NAME m_rho0 w m_k w m_theta w m_rhoc w)");
        Tabulated p[4];
        bool have[4] = {false, false, false, false};
        if (tk.rest.find('=') != std::string_view::npos) {
            // new form: rho0=V|FILE k=V|FILE theta=V|FILE [rhoc=V|FILE]
            static const char* keys[4] = {"rho0", "k", "theta", "rhoc"};
            std::string_view t;
            while (tk.next(t)) {
                const std::size_t eq = t.find('=');
                if (eq == std::string_view::npos || eq == 0 || eq + 1 == t.size())
                    fail("expected key=value, got " + show(t));
                const std::string_view key = t.substr(0, eq);
                int k = -1;
                for (int i = 0; i < 4; ++i)
                    if (key == keys[i]) k = i;
                if (k < 0)
                    fail("unknown rpv parameter " + show(key) + " (rho0, k, theta, rhoc)" +
                         did_you_mean(key, keys));
                if (have[k]) fail("rpv parameter '" + std::string(key) + "' given twice");
                p[k] = value_or_file(key, t.substr(eq + 1));
                have[k] = true;
            }
            for (int i = 0; i < 3; ++i)
                if (!have[i]) fail(std::string("rpv parameter '") + keys[i] + "' missing");
        } else {
            // legacy form: four srm parameter carriers, each times a weight (rho_c optional)
            int n = 0;
            std::string_view t;
            while (tk.next(t)) {
                if (n == 4) fail("rpv takes four 'material weight' pairs (rho0, k, theta, rhoc)");
                const std::uint32_t c = earlier(t);
                if (d_.materials[c].kind != MaterialDesc::Kind::srm)
                    fail("rpv parameter carrier '" + std::string(t) + "' is not an srm material");
                const double w = need_number(tk, "rpv weight");
                p[n] = scaled(d_.materials[c].reflectance, w);
                have[n] = true;
                ++n;
            }
            if (n < 3)
                fail("rpv takes four 'material weight' pairs (rho0, k, theta, rhoc); got " +
                     std::to_string(n));
        }
        if (!have[3]) p[3] = p[0];  // rho_c defaults to rho_0
        MaterialDesc* m = define(name, MaterialDesc::Kind::rpv);
        if (!m) return;
        m->rpv_rho0 = std::move(p[0]);
        m->rpv_k = std::move(p[1]);
        m->rpv_theta = std::move(p[2]);
        m->rpv_rhoc = std::move(p[3]);
    }

    void vpd(Tokens& tk) {
        const std::string_view name = need(tk, "material name (syntax: vpd NAME key=value ...)");
        // omega may be a spectrum (V|FILE); every other parameter is one number
        static const std::vector<std::string> keys{"omega", "theta", "a1",     "leaf_rho", "leaf_tau", "lad",
                                                   "radius", "chi",  "kappa1", "kappa2",   "multiple", "hotspot"};
        std::vector<std::pair<std::string, std::string>> params;
        Tabulated omega;
        std::string_view t;
        while (tk.next(t)) {
            const std::size_t eq = t.find('=');
            if (eq == std::string_view::npos || eq == 0 || eq + 1 == t.size())
                fail("expected key=value, got " + show(t));
            const std::string_view key = t.substr(0, eq), value = t.substr(eq + 1);
            if (std::find(keys.begin(), keys.end(), key) == keys.end())
                fail("unknown vpd parameter " + show(key) +
                     " (omega, theta, a1, leaf_rho, leaf_tau, lad, radius, chi, kappa1, kappa2, multiple, hotspot)" +
                     did_you_mean(key, keys));
            for (const auto& [k, v] : params)
                if (k == key) fail("vpd parameter '" + k + "' given twice");
            if (key == "omega") {
                omega = value_or_file(key, value);
            } else {
                double x;
                if (!parse_double(value, x) || !std::isfinite(x))
                    fail("vpd parameter '" + std::string(key) + "' needs a number, got " + show(value));
            }
            params.emplace_back(std::string(key), std::string(value));
        }
        if (params.empty()) fail("vpd needs key=value parameters");
        if (omega.x.empty()) fail("vpd parameter 'omega' missing (the leaves' single-scattering albedo)");
        MaterialDesc* m = define(name, MaterialDesc::Kind::vpd);
        if (!m) return;
        m->params = std::move(params);
        m->reflectance = std::move(omega);  // vpd: omega(lambda)
    }

    /// `matmap NAME FILE.matmap`: the .matmap file holds `material_map: IMAGE`, `attributes:`,
    /// then `DN material` lines. IMAGE resolves from the .matmap's folder, the library's folder,
    /// then MATLIB; a trailing frame suffix `.N` (legacy `x.hips.1`) is stripped if only the
    /// plain name exists (with a warning).
    void matmap(Tokens& tk) {
        const std::string_view name = need(tk, "material name (syntax: matmap NAME FILE.matmap)");
        const std::string_view file = need(tk, "matmap file (syntax: matmap NAME FILE.matmap)");
        no_more(tk, "matmap NAME FILE.matmap");
        const std::string path = resolve(file);
        const std::string text = read_whole_file(path, display_, int(line_));
        reject_binary(text, path);
        add_file(d_, path);
        std::string image_name;
        std::vector<std::pair<int, std::string>> dn;
        bool in_attributes = false;
        LineScanner lines(text);
        std::string_view line;
        auto bad = [&](const std::string& msg) {
            throw ParseError(path, int(lines.line_number()), msg);
        };
        while (lines.next(line)) {
            Tokens t{strip_comment(line)};
            std::string_view a;
            if (!t.next(a)) continue;
            if (a == "material_map:") {
                std::string_view img;
                if (!t.next(img)) bad("missing image after 'material_map:'");
                if (!t.empty()) bad("one image after 'material_map:'");
                image_name = std::string(img);
            } else if (a == "attributes:") {
                if (!t.empty()) bad("nothing may follow 'attributes:'");
                in_attributes = true;
            } else if (in_attributes) {
                std::int64_t v;
                if (!parse_int(a, v) || v < 0 || v > 65535)
                    bad("expected 'DN material' with an integer DN in [0, 65535], got " + show(a));
                std::string_view mat;
                if (!t.next(mat)) bad("missing material name after DN " + std::to_string(v));
                if (!t.empty()) bad("expected 'DN material'");
                for (const auto& e : dn)
                    if (e.first == int(v)) bad("DN " + std::to_string(v) + " given twice");
                dn.emplace_back(int(v), std::string(mat));
            } else {
                bad("expected 'material_map: IMAGE' or 'attributes:', got " + show(a) +
                    did_you_mean(a, std::vector<std::string>{"material_map:", "attributes:"}));
            }
        }
        if (image_name.empty()) throw ParseError(path, 0, "no 'material_map: IMAGE' line");
        if (dn.empty()) throw ParseError(path, 0, "no 'DN material' lines after 'attributes:'");
        std::vector<std::string> bases{folder_of(path), base_dir_};
        if (!matlib_dir_.empty()) bases.push_back(matlib_dir_);
        std::string tried;
        std::string image = resolve_file(image_name, bases, &tried);
        if (image.empty()) {
            const std::size_t dot = image_name.rfind('.');
            const bool frame =
                dot != std::string::npos && dot + 1 < image_name.size() &&
                std::all_of(image_name.begin() + std::ptrdiff_t(dot) + 1, image_name.end(),
                            [](char c) { return c >= '0' && c <= '9'; });
            if (frame) image = resolve_file(image_name.substr(0, dot), bases);
            if (image.empty())
                throw IoError(path, 0,
                              "material map image " + show(image_name) + " not found (looked for " +
                                  tried + ")");
            warn("material map image '" + image_name + "': using '" + image +
                 "' (frame suffix stripped)");
        }
        MaterialDesc* m = define(name, MaterialDesc::Kind::matmap);
        if (!m) return;
        m->image = image;
        m->dn_materials = std::move(dn);
    }

    void bump(Tokens& tk) {
        const std::string_view name = need(tk, "material name (syntax: bump NAME IMAGE [u|v|uv])");
        const std::string_view img = need(tk, "bump image (syntax: bump NAME IMAGE [u|v|uv])");
        std::string mode = "uv";
        std::string_view t;
        std::uint32_t base = kNone;
        double height = std::numeric_limits<double>::quiet_NaN();
        bool have_mode = false;
        while (tk.next(t)) {
            const std::size_t eq = t.find('=');
            if (eq == std::string_view::npos) {
                if (have_mode || base != kNone || !std::isnan(height))
                    fail("bump: the mode (u, v or uv) comes right after the image (syntax: bump NAME IMAGE [u|v|uv] "
                         "material=NAME height=H)");
                if (t != "u" && t != "v" && t != "uv") fail("bump mode must be u, v or uv, got " + show(t));
                mode = std::string(t);
                have_mode = true;
                continue;
            }
            const std::string_view key = t.substr(0, eq), value = t.substr(eq + 1);
            if (key == "material") {
                if (base != kNone) fail("bump parameter 'material' given twice");
                base = earlier(value);
                const MaterialDesc::Kind k = d_.materials[base].kind;
                if (k == MaterialDesc::Kind::bump || k == MaterialDesc::Kind::transparent)
                    fail("bump: the material under a bump map must scatter light and not be a bump map itself, got " +
                         show(value));
            } else if (key == "height") {
                if (!std::isnan(height)) fail("bump parameter 'height' given twice");
                if (!parse_double(value, height) || !std::isfinite(height))
                    fail("bump height needs a number (metres per image unit), got " + show(value));
            } else {
                fail("unknown bump parameter " + show(key) + " (material, height)" +
                     did_you_mean(key, std::vector<std::string>{"material", "height"}));
            }
        }
        const std::string image = resolve(img);
        MaterialDesc* m = define(name, MaterialDesc::Kind::bump);
        if (!m) return;
        m->image = image;
        m->bump_mode = mode;
        if (base != kNone) m->components = {base};
        m->bump_height = height;
    }

    /// `srmmap NAME IMAGE [nm=W1,W2,...]`: a Lambertian reflector whose reflectance is read per
    /// texel from the image's channels, one per wavelength (nm=, in channel order, ascending;
    /// without it the channels' names "650nm" ... or, for one channel, every wavelength).
    void srmmap(Tokens& tk) {
        const char* syn = "srmmap NAME IMAGE [nm=W1,W2,...]";
        const std::string_view name = need(tk, "material name (syntax: srmmap NAME IMAGE [nm=W1,W2,...])");
        const std::string_view img = need(tk, "reflectance image (syntax: srmmap NAME IMAGE [nm=W1,W2,...])");
        std::vector<double> nm;
        std::string_view t;
        while (tk.next(t)) {
            const std::size_t eq = t.find('=');
            const std::string_view key = eq == std::string_view::npos ? t : t.substr(0, eq);
            if (key != "nm" || eq == std::string_view::npos)
                fail("unknown srmmap parameter " + show(t) + " (syntax: " + syn + ")");
            if (!nm.empty()) fail("srmmap parameter 'nm' given twice");
            std::string_view list = t.substr(eq + 1);
            while (!list.empty()) {
                const std::size_t comma = list.find(',');
                const std::string_view item = list.substr(0, comma);
                double w = 0;
                if (!parse_double(item, w) || !(w > 0) || !std::isfinite(w))
                    fail("srmmap nm= needs positive wavelengths in nm separated by commas, got " + show(item));
                if (!nm.empty() && !(w > nm.back())) fail("srmmap nm= wavelengths must increase, got " + show(item));
                nm.push_back(w);
                list = comma == std::string_view::npos ? std::string_view{} : list.substr(comma + 1);
            }
            if (nm.empty()) fail("srmmap nm= needs at least one wavelength");
        }
        const std::string image = resolve(img);
        MaterialDesc* m = define(name, MaterialDesc::Kind::reflectance_map);
        if (!m) return;
        m->image = image;
        m->map_wavelengths = std::move(nm);
    }

    // --- Wavefront MTL (plain OBJ) ---
    void newmtl(Tokens& tk) {
        if (!mtl_mode_) fail("'newmtl' is Wavefront MTL: name the library *.mtl, or use 'srm'");
        const std::string_view name = need(tk, "material name");
        no_more(tk, "newmtl NAME");
        current_mtl_ = kNone;
        mtl_named_ = true;
        if (MaterialDesc* m = define(name, MaterialDesc::Kind::srm)) {
            m->reflectance = constant_table(1.0);
            current_mtl_ = std::uint32_t(m - d_.materials.data());
        }
    }
    void kd(Tokens& tk) {
        if (!mtl_mode_)
            fail("unknown material-library keyword 'Kd'" + did_you_mean("Kd", kMatlibKeywords));
        double rgb[3];
        for (double& c : rgb) c = need_number(tk, "Kd component");
        no_more(tk, "Kd r g b");
        if (current_mtl_ == kNone) {
            if (!seen_newmtl()) fail("'Kd' before any 'newmtl'");
            return;  // redefinition that was ignored
        }
        const double grey = (rgb[0] + rgb[1] + rgb[2]) / 3.0;
        if (rgb[0] != rgb[1] || rgb[1] != rgb[2]) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "Kd %g %g %g is averaged to a grey reflectance %g", rgb[0], rgb[1], rgb[2],
                          grey);
            warn("material '" + d_.materials[current_mtl_].name + "': " + buf +
                 " (an RGB colour has no spectrum: define the material with srm in a .matlib for a spectral "
                 "reflectance)");
        }
        d_.materials[current_mtl_].reflectance = constant_table(grey);
    }
    bool seen_newmtl() const { return current_mtl_ != kNone || mtl_named_; }
    void mtl_ignored(std::string_view kw) {
        if (!warned_mtl_)
            warn("Wavefront MTL statements other than newmtl/Kd are ignored (first: '" +
                 std::string(kw) + "')");
        warned_mtl_ = true;
    }

    SceneDescription& d_;
    std::string display_, base_dir_, matlib_dir_;
    std::uint32_t file_ = 0, line_ = 0;
    MaterialIndex index_;
    bool mtl_mode_ = false, warned_mtl_ = false, mtl_named_ = false;
    std::uint32_t current_mtl_ = kNone;
};

}  // namespace

void ensure_builtins(SceneDescription& d) {
    if (!d.materials.empty()) return;
    MaterialDesc white;
    white.name = "WHITE";
    white.kind = MaterialDesc::Kind::srm;
    white.reflectance = constant_table(1.0);
    MaterialDesc transparent;
    transparent.name = "TRANSPARENT";
    transparent.kind = MaterialDesc::Kind::transparent;
    d.materials.push_back(std::move(white));
    d.materials.push_back(std::move(transparent));
}

void load_matlib_text(SceneDescription& d, std::string_view text, const std::string& display,
                      const std::string& base_dir, const std::string& matlib_dir) {
    MatlibParser(d, display, base_dir, matlib_dir).parse(text);
}

void load_matlib_file(SceneDescription& d, const std::string& resolved,
                      const std::string& matlib_dir, const std::string& err_file, int err_line) {
    if (std::find(d.files.begin(), d.files.end(), resolved) != d.files.end()) {
        ensure_builtins(d);
        return;  // already loaded
    }
    const std::string text = read_whole_file(resolved, err_file, err_line);
    load_matlib_text(d, text, resolved, folder_of(resolved), matlib_dir);
}

}  // namespace detail

void read_material_library(const std::string& path, SceneDescription& into,
                           const std::string& matlib_env) {
    const std::string dir = detail::matlib_folder(matlib_env);
    std::string tried;
    std::vector<std::string> bases{std::string()};
    if (!dir.empty()) bases.push_back(dir);
    const std::string r = detail::resolve_file(path, bases, &tried);
    if (r.empty()) throw IoError(path, 0, "material library not found (looked for " + tried + ")");
    detail::load_matlib_file(into, r, dir, {}, 0);
}

void parse_material_library_text(std::string_view text, const std::string& display_name,
                                 SceneDescription& into, const std::string& matlib_env) {
    detail::load_matlib_text(into, text, display_name, std::string(),
                             detail::matlib_folder(matlib_env));
}

std::uint32_t find_material(const SceneDescription& scene, std::string_view name) {
    for (std::size_t i = 0; i < scene.materials.size(); ++i)
        if (scene.materials[i].name == name) return std::uint32_t(i);
    return kNone;
}

std::uint32_t find_group(const SceneDescription& scene, std::string_view name) {
    for (std::size_t i = 0; i < scene.groups.size(); ++i)
        if (scene.groups[i].name == name) return std::uint32_t(i);
    return kNone;
}

}  // namespace ararat::io
