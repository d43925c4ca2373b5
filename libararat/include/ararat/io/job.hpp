#pragma once
/// \file
/// The job model (FORMATS.md §3): what to render, read from TOML or built in code. Every field
/// has its default here; paths are resolved against the job file's folder by the loader.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ararat::io {

/// A number, or a spectrum file (wavelength_nm, value rows).
struct SpectrumSpec {
    double value = 0.0;
    std::string file;  ///< non-empty: read the spectrum from this file
};

struct JobSpec {
    std::string source;  ///< the job file ("" when built in code); base of relative paths

    struct Scene {
        std::string objects;                 ///< extended Wavefront scene (required)
        std::vector<std::string> materials;  ///< material libraries (optional if the scene says mtllib)
        bool periodic = false;
        std::optional<std::array<double, 4>> tile;  ///< xmin ymin xmax ymax
    } scene;

    struct Spectral {
        std::vector<double> bands_nm;  ///< impulse bands, or:
        std::string rsr;               ///< CSV: wavelength_nm, then one response column per band
    } spectral;

    struct Sun {
        double zenith_deg = 30.0;
        double azimuth_deg = 0.0;
        SpectrumSpec irradiance{1.0, {}};
        double half_angle_deg = 0.0;
    } sun;

    struct Sky {
        SpectrumSpec radiance{0.0, {}};
    } sky;

    struct Sensor {
        std::string type = "brf";  ///< brf | perspective | albedo
        std::vector<double> view_zenith_deg{0.0};
        std::vector<double> view_azimuth_deg{0.0};
        std::optional<std::array<double, 4>> target;  ///< default: the tile / scene xy bounds
        std::optional<double> reference_z;           ///< default: highest horizontal plane, else bounds
        // perspective
        std::array<double, 3> position{0, 0, 10};
        std::array<double, 3> look_at{0, 0, 0};
        double fov_deg = 30.0;
        std::array<int, 2> pixels{64, 64};
        std::int64_t samples_per_pixel = 16;
    } sensor;

    struct Sampling {
        std::int64_t rays_per_view = 100000;
        int max_order = 0;       ///< 0 = unlimited (Russian roulette)
        int branching = 1;
        std::uint64_t seed = 1;
        double target_rel_error = 0.0;
        std::int64_t max_rays_per_view = 0;  ///< cap for target_rel_error (0: 64 x rays_per_view)
        int orders_tallied = 0;              ///< by-order tallies kept (0: max_order, or 10)
    } sampling;

    struct Output {
        std::string json;   ///< results JSON ("" = none)
        std::string image;  ///< images (EXR/TIFF), one per view ("" = none)
    } output;
};

/// Loads and validates a job file; `overrides` are "key=value" strings (`--set`), applied
/// before validation, the value parsed as TOML (a bare word is taken as a string).
/// Throws JobError "file:line: message" (unknown keys with a did-you-mean, wrong types,
/// out-of-range values, missing files) before any tracing starts.
JobSpec load_job(const std::string& path, const std::vector<std::string>& overrides = {});

/// The same from TOML text; `path` names it in messages and anchors relative paths.
JobSpec parse_job(const std::string& toml_text, const std::string& path,
                  const std::vector<std::string>& overrides = {});

/// Checks a job built in code (the same checks as the loader, without source lines).
void validate_job(const JobSpec& job);

/// The fully resolved job as JSON text (defaults filled in), as echoed in results.
std::string job_to_json(const JobSpec& job);

}  // namespace ararat::io
