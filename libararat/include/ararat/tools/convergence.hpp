#pragma once
/// \file
/// Convergence of a job's estimates against a known answer (what `ararat convergence` prints;
/// docs/tools.md): the job rendered at increasing ray counts, several independent seeds per
/// count, and at each count the RMS error against the reference, the RMS of the reported
/// standard errors, their ratio (the calibration of the error bars: near 1 when they are
/// honest) and the tracing time. std types only; implemented in ararat::job
/// (src/job/convergence.cpp).
///
/// Definitions, per level of N rays per view with K replicates (runs r), views v, bands b,
/// estimate x, reported standard error s and reference t:
/// - rms_error = sqrt(mean over r, v, b of (x - t)^2): measured, not estimated from one run;
/// - rms_stderr = sqrt(mean over r, v, b of s^2);
/// - ratio = rms_error / rms_stderr (NaN when every s is 0);
/// - the same per view and band over the replicates alone;
/// - cpu_seconds, wall_seconds: the mean over the replicates of RunStats::trace_cpu_seconds
///   and trace_seconds (the cost of one run of N rays per view);
/// - figure_of_merit = 1 / (rms_error^2 cpu_seconds): constant when the error falls as
///   1/sqrt(N) at a cost proportional to N (NaN when either is 0).
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"

namespace ararat::tools {

/// The known answer: one number for every view and band, or values per view read from a file.
struct ReferenceValues {
    std::string source;         ///< the number as given, or the file it was read from
    std::string kind;           ///< "number", "json" or "text"
    std::optional<double> all;  ///< kind "number": the value of every view and band
    struct View {
        double zenith_deg = 0, azimuth_deg = 0;
        std::vector<double> value;  ///< one per band
        int line = 0;               ///< text: the line it came from (0 for JSON)
    };
    std::vector<View> views;
    std::vector<double> bands_nm;  ///< JSON with `bands_nm`: checked against the run's (else empty)
};

/// Reads `--reference`: a finite number ("0.3"; a file named like a number needs "./"); else a
/// file, JSON when its first non-blank character is `{` (a results JSON, docs/results.md, or
/// any object with `views: [{zenith_deg, azimuth_deg, brf: [per band]}]` and optionally
/// `bands_nm`), otherwise a text table of lines `ZENITH AZIMUTH VALUE...` (degrees, one value
/// per band; `#` starts a comment). Throws IoError / ParseError "file[:line]: message".
ReferenceValues read_reference(const std::string& spec);

/// The reference value of each view and band of a run, [view][band]. A view matches a
/// reference view of the same zenith and azimuth (modulo 360) to 1e-6 degrees; at zenith 0
/// any azimuth matches. Throws ParseError naming the reference for a view it lacks, a band
/// count that differs, or bands_nm that differ (1e-6 nm).
std::vector<std::vector<double>> match_reference(const ReferenceValues& ref, const io::RunResult& run);

/// The default ray counts: rays_per_view / 16, / 8, / 4, / 2 and rays_per_view (rounded,
/// at least 1, duplicates dropped).
std::vector<std::int64_t> default_ray_levels(std::int64_t rays_per_view);

struct ConvergenceOptions {
    std::vector<std::int64_t> rays;  ///< rays per view of each level (empty: default_ray_levels)
    int replicates = 4;              ///< independent runs per level
    int threads = 0;                 ///< as io::RunOptions::threads
    std::string command_line;        ///< recorded in the report
    std::function<void(const std::string&)> warn;  ///< each distinct render warning, once
};

/// One view and band at one level, over the replicates.
struct ConvergenceCell {
    double mean = 0;        ///< mean of the replicates' estimates
    double rms_error = 0;   ///< sqrt(mean (x - t)^2)
    double rms_stderr = 0;  ///< sqrt(mean s^2)
    double ratio = 0;       ///< rms_error / rms_stderr (NaN when rms_stderr is 0)
};

struct ConvergenceLevel {
    std::int64_t rays = 0;                    ///< rays (camera paths) per view of each run
    std::vector<std::uint64_t> seeds;         ///< one per replicate
    double rms_error = 0, rms_stderr = 0, ratio = 0;
    double max_abs_error = 0;                 ///< over replicates, views and bands
    double cpu_seconds = 0, wall_seconds = 0;  ///< mean per run, of the tracing alone
    double figure_of_merit = 0;               ///< 1 / (rms_error^2 cpu_seconds)
    std::vector<std::vector<ConvergenceCell>> cells;  ///< [view][band]
};

struct ConvergenceReport {
    std::string version;       ///< library version
    std::string job;           ///< the job file
    std::string command_line;
    std::string sensor, quantity;  ///< as in the results (docs/results.md)
    ReferenceValues reference;
    std::vector<std::vector<double>> reference_values;  ///< [view][band], as matched
    std::vector<std::array<double, 2>> views;           ///< zenith, azimuth (degrees)
    std::vector<double> bands_nm;
    std::vector<std::string> band_names;
    int replicates = 0, threads = 0;
    std::uint64_t base_seed = 0;  ///< the job's sampling.seed; run i (level x replicates + replicate) uses base_seed + i
    std::vector<ConvergenceLevel> levels;
    /// Least-squares slope of log(rms_error) against log(rays) and against log(cpu_seconds)
    /// over the levels with a positive error (and time); NaN with fewer than two such levels.
    double slope_rays = 0, slope_cpu = 0;
    double build_seconds = 0;  ///< reading and building the scene (once)
    double total_cpu_seconds = 0, total_wall_seconds = 0;  ///< tracing, every run
    std::vector<std::string> warnings;  ///< the renders' warnings, each once
};

/// Throws JobError when `job` cannot be studied: a perspective job (its rays are pixels x
/// samples_per_pixel, not sampling.rays_per_view). Cheap: call it before preparing the scene.
void check_convergence_job(const io::JobSpec& job);

/// Renders `job` (read with io::load_job) on `scene` (io::PreparedScene::load(job)) at each
/// level, `replicates` times with seeds job.sampling.seed + run index, with output.json and
/// output.image cleared (nothing the job names is written) and target_rel_error set to 0 (each
/// run traces exactly its ray count), and compares with `ref` (matched after the first run,
/// before any other). Throws what check_convergence_job, io::run_job and match_reference throw.
/// `on_level` (optional) is called after each level.
ConvergenceReport run_convergence(const io::JobSpec& job, const io::PreparedScene& scene, const ReferenceValues& ref,
                                  const ConvergenceOptions& options,
                                  const std::function<void(const ConvergenceLevel&)>& on_level = {});

/// The report as JSON text (docs/tools.md); non-finite numbers as null.
std::string convergence_to_json(const ConvergenceReport& r);

}  // namespace ararat::tools
