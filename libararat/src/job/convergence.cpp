// Convergence of a job against a known answer (ararat/tools/convergence.hpp, docs/tools.md).
#include "ararat/tools/convergence.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "ararat/core/error.hpp"
#include "ararat/core/version.hpp"

namespace ararat::tools {

namespace {
using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The whole of `s` as a finite number, else nothing.
std::optional<double> parse_number(const std::string& s) {
    double v = 0;
    const char* end = s.data() + s.size();
    const auto [p, ec] = std::from_chars(s.data(), end, v);
    if (ec != std::errc() || p != end || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::string angles(double zenith, double azimuth) {
    std::ostringstream o;
    o << "(" << zenith << ", " << azimuth << ")";
    return o.str();
}

ReferenceValues read_json_reference(const std::string& path, const std::string& text) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error& e) {
        throw ParseError(path, 0, std::string("not valid JSON: ") + e.what());
    }
    ReferenceValues r;
    r.source = path;
    r.kind = "json";
    if (!j.is_object() || !j.contains("views") || !j["views"].is_array() || j["views"].empty())
        throw ParseError(path, 0, "a JSON reference needs a non-empty list `views` (docs/tools.md)");
    auto number = [&](const json& x, const std::string& what) {
        if (!x.is_number()) throw ParseError(path, 0, what + " must be a number");
        return x.get<double>();
    };
    for (std::size_t i = 0; i < j["views"].size(); ++i) {
        const json& v = j["views"][i];
        const std::string at = "views[" + std::to_string(i) + "]";
        if (!v.is_object() || !v.contains("brf") || !v["brf"].is_array() || v["brf"].empty())
            throw ParseError(path, 0, at + " needs `brf`, a list of one number per band");
        ReferenceValues::View rv;
        rv.zenith_deg = number(v.value("zenith_deg", json()), at + ".zenith_deg");
        rv.azimuth_deg = number(v.value("azimuth_deg", json()), at + ".azimuth_deg");
        for (std::size_t b = 0; b < v["brf"].size(); ++b)
            rv.value.push_back(number(v["brf"][b], at + ".brf[" + std::to_string(b) + "]"));
        r.views.push_back(rv);
    }
    if (j.contains("bands_nm")) {
        if (!j["bands_nm"].is_array()) throw ParseError(path, 0, "bands_nm must be a list of numbers");
        for (std::size_t b = 0; b < j["bands_nm"].size(); ++b)
            r.bands_nm.push_back(number(j["bands_nm"][b], "bands_nm[" + std::to_string(b) + "]"));
    }
    return r;
}

ReferenceValues read_text_reference(const std::string& path, const std::string& text) {
    ReferenceValues r;
    r.source = path;
    r.kind = "text";
    std::istringstream in(text);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
        line = line.substr(0, line.find('#'));
        std::istringstream words(line);
        std::vector<double> x;
        for (std::string w; words >> w;) {
            const auto v = parse_number(w);
            if (!v) throw ParseError(path, n, "expected numbers 'ZENITH AZIMUTH VALUE...', got '" + w + "'");
            x.push_back(*v);
        }
        if (x.empty()) continue;
        if (x.size() < 3)
            throw ParseError(path, n, "expected 'ZENITH AZIMUTH VALUE...' (degrees, one value per band), got " +
                                          std::to_string(x.size()) + " number(s)");
        r.views.push_back({x[0], x[1], std::vector<double>(x.begin() + 2, x.end()), n});
    }
    if (r.views.empty()) throw ParseError(path, 0, "no values (lines 'ZENITH AZIMUTH VALUE...', docs/tools.md)");
    return r;
}

bool same_view(const ReferenceValues::View& r, double zenith, double azimuth) {
    if (std::abs(r.zenith_deg - zenith) > 1e-6) return false;
    if (zenith == 0.0) return true;
    const double d = std::remainder(r.azimuth_deg - azimuth, 360.0);
    return std::abs(d) <= 1e-6;
}

double rms(double sum_sq, double n) { return n > 0 ? std::sqrt(sum_sq / n) : 0.0; }
double ratio(double a, double b) { return b > 0 ? a / b : kNaN; }

/// Least-squares slope of log y against log x over the points with x > 0 and y > 0.
double log_slope(const std::vector<double>& x, const std::vector<double>& y) {
    std::vector<std::pair<double, double>> p;
    for (std::size_t i = 0; i < x.size(); ++i)
        if (x[i] > 0 && y[i] > 0 && std::isfinite(y[i])) p.emplace_back(std::log(x[i]), std::log(y[i]));
    if (p.size() < 2) return kNaN;
    double mx = 0, my = 0;
    for (const auto& [a, b] : p) mx += a, my += b;
    mx /= double(p.size());
    my /= double(p.size());
    double sxy = 0, sxx = 0;
    for (const auto& [a, b] : p) sxy += (a - mx) * (b - my), sxx += (a - mx) * (a - mx);
    return sxx > 0 ? sxy / sxx : kNaN;
}

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
}  // namespace

ReferenceValues read_reference(const std::string& spec) {
    if (const auto v = parse_number(spec)) {
        ReferenceValues r;
        r.source = spec;
        r.kind = "number";
        r.all = *v;
        return r;
    }
    std::ifstream in(spec, std::ios::binary);
    if (!in) throw IoError(spec, 0, "cannot read the reference (neither a number nor a readable file)");
    std::ostringstream s;
    s << in.rdbuf();
    const std::string text = s.str();
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && text[first] == '{') return read_json_reference(spec, text);
    return read_text_reference(spec, text);
}

std::vector<std::vector<double>> match_reference(const ReferenceValues& ref, const io::RunResult& run) {
    const std::size_t bands = run.bands_nm.size();
    std::vector<std::vector<double>> out;
    if (ref.all) {
        for (std::size_t v = 0; v < run.views.size(); ++v) out.emplace_back(bands, *ref.all);
        return out;
    }
    if (!ref.bands_nm.empty()) {
        bool same = ref.bands_nm.size() == bands;
        for (std::size_t b = 0; same && b < bands; ++b) same = std::abs(ref.bands_nm[b] - run.bands_nm[b]) <= 1e-6;
        if (!same) {
            std::ostringstream o;
            o << "its bands_nm [";
            for (std::size_t b = 0; b < ref.bands_nm.size(); ++b) o << (b ? ", " : "") << ref.bands_nm[b];
            o << "] differ from the job's [";
            for (std::size_t b = 0; b < bands; ++b) o << (b ? ", " : "") << run.bands_nm[b];
            o << "]";
            throw ParseError(ref.source, 0, o.str());
        }
    }
    for (const auto& v : run.views) {
        const auto it = std::find_if(ref.views.begin(), ref.views.end(),
                                     [&](const ReferenceValues::View& r) { return same_view(r, v.zenith_deg, v.azimuth_deg); });
        if (it == ref.views.end())
            throw ParseError(ref.source, 0, "no value for the job's view " + angles(v.zenith_deg, v.azimuth_deg) +
                                                " (zenith, azimuth in degrees)");
        if (it->value.size() != bands)
            throw ParseError(ref.source, it->line,
                             std::to_string(it->value.size()) + " value(s) for view " +
                                 angles(it->zenith_deg, it->azimuth_deg) + ", the job has " + std::to_string(bands) +
                                 " band(s)");
        out.push_back(it->value);
    }
    return out;
}

std::vector<std::int64_t> default_ray_levels(std::int64_t rays_per_view) {
    std::vector<std::int64_t> out;
    for (int d : {16, 8, 4, 2, 1}) {
        const auto n = std::max<std::int64_t>(1, std::llround(double(rays_per_view) / d));
        if (out.empty() || out.back() != n) out.push_back(n);
    }
    return out;
}

void check_convergence_job(const io::JobSpec& job) {
    if (job.sensor.type == "perspective")
        throw JobError(job.source, 0,
                       "convergence needs a brf or albedo sensor (a perspective job's rays are pixels x "
                       "samples_per_pixel, not sampling.rays_per_view)");
}

ConvergenceReport run_convergence(const io::JobSpec& job, const io::PreparedScene& scene, const ReferenceValues& ref,
                                  const ConvergenceOptions& options,
                                  const std::function<void(const ConvergenceLevel&)>& on_level) {
    check_convergence_job(job);
    if (options.replicates < 1) throw JobError("convergence: replicates must be >= 1");
    const std::vector<std::int64_t> levels = options.rays.empty() ? default_ray_levels(job.sampling.rays_per_view)
                                                                  : options.rays;
    ConvergenceReport rep;
    rep.version = kVersion;
    rep.job = job.source;
    rep.command_line = options.command_line;
    rep.reference = ref;
    rep.replicates = options.replicates;
    rep.base_seed = job.sampling.seed;
    rep.build_seconds = scene.build_seconds();
    std::set<std::string> warned;
    io::RunOptions ro;
    ro.threads = options.threads;
    ro.command_line = options.command_line;
    ro.warn = [&](const std::string& w) {
        if (!warned.insert(w).second) return;
        rep.warnings.push_back(w);
        if (options.warn) options.warn(w);
    };
    std::uint64_t run_index = 0;
    for (const std::int64_t n : levels) {
        ConvergenceLevel lv;
        lv.rays = n;
        std::vector<std::vector<double>> sum_x, sum_e2, sum_s2;
        double all_e2 = 0, all_s2 = 0, count = 0;
        for (int k = 0; k < options.replicates; ++k, ++run_index) {
            io::JobSpec j = job;
            j.sampling.rays_per_view = n;
            j.sampling.seed = job.sampling.seed + run_index;
            j.sampling.target_rel_error = 0.0;  // a fixed count per level: no adaptive sampling
            j.sampling.target_abs_error = 0.0;
            j.output.json.clear();
            j.output.image.clear();
            const io::RunResult r = io::run_job(j, scene, ro);
            if (rep.views.empty()) {  // the first run: what the job renders, and the reference for it
                rep.reference_values = match_reference(ref, r);
                rep.sensor = r.sensor;
                rep.quantity = r.quantity;
                rep.bands_nm = r.bands_nm;
                rep.band_names = r.band_names;
                rep.threads = r.stats.threads;
                for (const auto& v : r.views) rep.views.push_back({v.zenith_deg, v.azimuth_deg});
            }
            if (sum_x.empty()) {
                const std::vector<std::vector<double>> zero(rep.views.size(), std::vector<double>(rep.bands_nm.size()));
                sum_x = sum_e2 = sum_s2 = zero;
            }
            lv.seeds.push_back(j.sampling.seed);
            lv.cpu_seconds += r.stats.trace_cpu_seconds / options.replicates;
            lv.wall_seconds += r.stats.trace_seconds / options.replicates;
            rep.total_cpu_seconds += r.stats.trace_cpu_seconds;
            rep.total_wall_seconds += r.stats.trace_seconds;
            for (std::size_t v = 0; v < rep.views.size(); ++v)
                for (std::size_t b = 0; b < rep.bands_nm.size(); ++b) {
                    const double x = r.views[v].brf.value[b], s = r.views[v].brf.stderr[b];
                    const double e = x - rep.reference_values[v][b];
                    sum_x[v][b] += x;
                    sum_e2[v][b] += e * e;
                    sum_s2[v][b] += s * s;
                    all_e2 += e * e;
                    all_s2 += s * s;
                    count += 1;
                    lv.max_abs_error = std::max(lv.max_abs_error, std::abs(e));
                }
        }
        const double k = options.replicates;
        lv.cells.resize(rep.views.size());
        for (std::size_t v = 0; v < rep.views.size(); ++v)
            for (std::size_t b = 0; b < rep.bands_nm.size(); ++b) {
                ConvergenceCell c;
                c.mean = sum_x[v][b] / k;
                c.rms_error = rms(sum_e2[v][b], k);
                c.rms_stderr = rms(sum_s2[v][b], k);
                c.ratio = ratio(c.rms_error, c.rms_stderr);
                lv.cells[v].push_back(c);
            }
        lv.rms_error = rms(all_e2, count);
        lv.rms_stderr = rms(all_s2, count);
        lv.ratio = ratio(lv.rms_error, lv.rms_stderr);
        lv.figure_of_merit =
            lv.rms_error > 0 && lv.cpu_seconds > 0 ? 1.0 / (lv.rms_error * lv.rms_error * lv.cpu_seconds) : kNaN;
        rep.levels.push_back(lv);
        if (on_level) on_level(rep.levels.back());
    }
    std::vector<double> rays, cpu, err;
    for (const auto& lv : rep.levels) {
        rays.push_back(double(lv.rays));
        cpu.push_back(lv.cpu_seconds);
        err.push_back(lv.rms_error);
    }
    rep.slope_rays = log_slope(rays, err);
    rep.slope_cpu = log_slope(cpu, err);
    return rep;
}

std::string convergence_to_json(const ConvergenceReport& r) {
    json o;
    o["ararat_version"] = r.version;
    o["job"] = r.job;
    o["command_line"] = r.command_line;
    o["sensor"] = r.sensor;
    o["quantity"] = r.quantity;
    o["bands_nm"] = r.bands_nm;
    o["band_names"] = r.band_names;
    json views = json::array();
    for (const auto& v : r.views) views.push_back({{"zenith_deg", v[0]}, {"azimuth_deg", v[1]}});
    o["views"] = views;
    o["reference"] = {{"source", r.reference.source}, {"kind", r.reference.kind}, {"values", r.reference_values}};
    o["replicates"] = r.replicates;
    o["threads"] = r.threads;
    o["base_seed"] = r.base_seed;
    json levels = json::array();
    for (const auto& lv : r.levels) {
        json cells = json::array();
        for (std::size_t v = 0; v < lv.cells.size(); ++v) {
            json mean = json::array(), e = json::array(), s = json::array(), q = json::array();
            for (const auto& c : lv.cells[v]) {
                mean.push_back(num(c.mean));
                e.push_back(num(c.rms_error));
                s.push_back(num(c.rms_stderr));
                q.push_back(num(c.ratio));
            }
            cells.push_back({{"zenith_deg", r.views[v][0]},
                             {"azimuth_deg", r.views[v][1]},
                             {"mean", mean},
                             {"rms_error", e},
                             {"rms_stderr", s},
                             {"ratio", q}});
        }
        levels.push_back({{"rays", lv.rays},
                          {"seeds", lv.seeds},
                          {"rms_error", num(lv.rms_error)},
                          {"rms_stderr", num(lv.rms_stderr)},
                          {"ratio", num(lv.ratio)},
                          {"max_abs_error", num(lv.max_abs_error)},
                          {"cpu_seconds", num(lv.cpu_seconds)},
                          {"wall_seconds", num(lv.wall_seconds)},
                          {"figure_of_merit", num(lv.figure_of_merit)},
                          {"views", cells}});
    }
    o["levels"] = levels;
    o["slope"] = {{"rays", num(r.slope_rays)}, {"cpu_seconds", num(r.slope_cpu)}};
    o["stats"] = {{"build_seconds", r.build_seconds},
                  {"total_cpu_seconds", r.total_cpu_seconds},
                  {"total_wall_seconds", r.total_wall_seconds}};
    o["warnings"] = r.warnings;
    return o.dump(2) + "\n";
}

}  // namespace ararat::tools
