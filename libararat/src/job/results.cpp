// Results JSON (FORMATS.md §4): every estimate field has a matching standard error field.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <system_error>

#include "ararat/core/error.hpp"
#include "ararat/io/results.hpp"

namespace ararat::io {

namespace {
using nlohmann::json;

json finite_or_null(const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(std::isfinite(x) ? json(x) : json(nullptr));
    return a;
}
}  // namespace

std::string results_to_json(const RunResult& r) {
    json o;
    o["ararat_version"] = r.version;
    o["job"] = json::parse(r.job_json);
    o["sensor"] = r.sensor;
    o["bands_nm"] = r.bands_nm;
    o["band_names"] = r.band_names;
    const bool radiance = r.sensor == "perspective";
    json views = json::array();
    for (const auto& v : r.views) {
        json j;
        j["zenith_deg"] = v.zenith_deg;
        j["azimuth_deg"] = v.azimuth_deg;
        j["rays"] = v.rays;
        j[radiance ? "radiance" : "brf"] = finite_or_null(v.brf.value);
        j["stderr"] = finite_or_null(v.brf.stderr);
        j["single_uncollided"] = finite_or_null(v.single_uncollided.value);
        j["single_uncollided_stderr"] = finite_or_null(v.single_uncollided.stderr);
        j["single_collided"] = finite_or_null(v.single_collided.value);
        j["single_collided_stderr"] = finite_or_null(v.single_collided.stderr);
        j["multiple"] = finite_or_null(v.multiple.value);
        j["multiple_stderr"] = finite_or_null(v.multiple.stderr);
        json bo = json::array(), bs = json::array();
        for (const auto& e : v.by_order) {
            bo.push_back(finite_or_null(e.value));
            bs.push_back(finite_or_null(e.stderr));
        }
        j["by_order"] = bo;
        j["by_order_stderr"] = bs;
        if (!v.image.empty()) j["image"] = v.image;
        views.push_back(j);
    }
    o["views"] = views;
    if (r.albedo) o["albedo"] = {{"value", finite_or_null(r.albedo->value)}, {"stderr", finite_or_null(r.albedo->stderr)}};
    o["stats"] = {{"rays_traced", r.stats.rays_traced},     {"shadow_rays", r.stats.shadow_rays},
                  {"camera_paths", r.stats.camera_paths},   {"depth_limited_paths", r.stats.depth_limited},
                  {"seconds", r.stats.seconds},             {"build_seconds", r.stats.build_seconds},
                  {"trace_seconds", r.stats.trace_seconds}, {"trace_cpu_seconds", r.stats.trace_cpu_seconds},
                  {"threads", r.stats.threads},             {"scene_primitives", r.stats.scene_primitives},
                  {"stored_primitives", r.stats.stored_primitives}, {"memory_bytes", r.stats.memory_bytes}};
    o["warnings"] = r.warnings;
    return o.dump(2) + "\n";
}

void write_text_atomic(const std::string& path, const std::string& text) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    std::error_code ec;
    if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
    std::string tmp_name(1, '.');
    tmp_name.append(target.filename().string()).append(".tmp");
    const fs::path tmp = target.parent_path() / tmp_name;
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) throw IoError(path, 0, "cannot write (folder missing or not writable)");
        out << text;
        out.flush();
        if (!out) {
            fs::remove(tmp, ec);
            throw IoError(path, 0, "write failed (disk full?)");
        }
    }
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw IoError(path, 0, "cannot move the file into place: " + ec.message());
    }
}

}  // namespace ararat::io
