// `ararat convergence JOB.toml --reference VALUE|FILE [--rays N1,N2,...] [--replicates K]
// [--threads N] [--set k=v]... [-o report.json] [--plot report.png]`: RMS error against a known
// answer, the reported standard errors and the tracing time at increasing ray counts
// (docs/tools.md; ararat/tools/convergence.hpp).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "ararat/tools/convergence.hpp"
#include "commands.hpp"

extern char** environ;

namespace ararat::cli {
namespace {

struct ConvergenceCliOptions {
    std::string job, reference, rays, output, plot;
    std::vector<std::string> sets;
    int replicates = 4, threads = 0;
};

/// "1000,4000,1.6e4" -> ray counts; each a whole number in [1, 2^32].
std::vector<std::int64_t> parse_rays(const std::string& s) {
    std::vector<std::int64_t> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ',');) {
        double v = 0;
        const auto [p, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
        if (item.empty() || ec != std::errc() || p != item.data() + item.size() || v < 1 || v > 4294967296.0 ||
            v != std::floor(v))
            throw CLI::ValidationError("--rays", "expected a comma list of whole ray counts in [1, 2^32], got '" +
                                                     item + "'");
        out.push_back(std::int64_t(v));
    }
    if (out.empty()) throw CLI::ValidationError("--rays", "expected a comma list of ray counts");
    return out;
}

/// Fails now, not after the renders, when `path` cannot be written: its nearest existing folder
/// is not a writable folder (io::write_text_atomic creates the missing ones).
void check_writable(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path dir = fs::absolute(fs::path(path), ec).parent_path();
    while (!dir.empty() && !fs::exists(dir, ec) && dir != dir.root_path()) dir = dir.parent_path();
    if (!fs::is_directory(dir, ec) || access(dir.c_str(), W_OK) != 0)
        throw IoError(path, 0, "cannot write (folder missing or not writable)");
}

/// "1.23e-02", or "-" for a number that is not finite (a ratio with zero standard errors).
std::string fmt(double x, const char* f = "%.3e") {
    if (!std::isfinite(x)) return "-";
    char b[32];
    std::snprintf(b, sizeof b, f, x);
    return b;
}

std::string table(const tools::ConvergenceReport& r) {
    std::ostringstream o;
    o << "convergence of " << r.job << " against " << r.reference.source << " (" << r.reference.kind << ")\n";
    o << r.sensor << " sensor (" << r.quantity << "), " << r.views.size() << " view(s) x " << r.bands_nm.size()
      << " band(s), " << r.replicates << " replicate(s) per level, seeds " << r.base_seed << ".."
      << r.base_seed + r.levels.size() * std::size_t(r.replicates) - 1 << ", " << r.threads << " thread(s)\n";
    char line[200];
    std::snprintf(line, sizeof line, "%12s %11s %11s %9s %11s %10s %10s %11s\n", "rays", "rms error", "rms SE",
                  "error/SE", "max |error|", "CPU s", "wall s", "1/(e^2 CPU)");
    o << line;
    for (const auto& lv : r.levels) {
        std::snprintf(line, sizeof line, "%12lld %11s %11s %9s %11s %10s %10s %11s\n", static_cast<long long>(lv.rays),
                      fmt(lv.rms_error).c_str(), fmt(lv.rms_stderr).c_str(), fmt(lv.ratio, "%.3f").c_str(),
                      fmt(lv.max_abs_error).c_str(), fmt(lv.cpu_seconds, "%.4f").c_str(),
                      fmt(lv.wall_seconds, "%.4f").c_str(), fmt(lv.figure_of_merit, "%.3e").c_str());
        o << line;
    }
    o << "slope of log(rms error): " << fmt(r.slope_rays, "%.3f") << " against log(rays), "
      << fmt(r.slope_cpu, "%.3f") << " against log(CPU s) (1/sqrt(N): -0.5)\n";
    return o.str();
}

/// Runs scripts/plot_convergence.py REPORT PLOT with python3 (the script moves to its
/// repository's .venv when there is one); its messages go to stderr, the file name it prints
/// nowhere. Returns "" when the plot was written, else why not.
std::string run_plot_script(const std::string& report, const std::string& plot) {
    const std::string script = std::string(ARARAT_SOURCE_DIR) + "/scripts/plot_convergence.py";
    if (access(script.c_str(), R_OK) != 0) return "the plot script " + script + " is missing";
    std::vector<std::string> args = {"python3", script, report, plot};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    std::fflush(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, "python3", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return std::string("cannot run python3 (") + std::strerror(rc) + ")";
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return {};
    if (WIFEXITED(status) && WEXITSTATUS(status) == 3) return "matplotlib is not available";
    return "the plot script failed (" + std::string(WIFEXITED(status) ? "status " + std::to_string(WEXITSTATUS(status))
                                                                      : "killed") + ")";
}

int run_convergence_cmd(const ConvergenceCliOptions& o, const GlobalOptions& g) {
    if (!o.plot.empty() && o.output.empty())
        throw CLI::ValidationError("--plot", "needs -o REPORT.json (the plot is drawn from the report)");
    tools::ConvergenceOptions co;
    if (!o.rays.empty()) co.rays = parse_rays(o.rays);
    co.replicates = o.replicates;
    co.threads = o.threads;
    co.command_line = g.command_line;
    co.warn = [&g](const std::string& w) {
        if (!g.quiet) std::cerr << "ararat: warning: " << w << "\n";
    };
    const tools::ReferenceValues ref = tools::read_reference(o.reference);
    if (!o.output.empty()) check_writable(o.output);
    const io::JobSpec job = io::load_job(o.job, o.sets);
    tools::check_convergence_job(job);
    const auto scene = io::PreparedScene::load(job, o.threads);
    const tools::ConvergenceReport r =
        tools::run_convergence(job, *scene, ref, co, [&g, &co](const tools::ConvergenceLevel& lv) {
            if (!g.quiet)
                std::cerr << "ararat: " << lv.rays << " rays per view x " << co.replicates << ": rms error "
                          << fmt(lv.rms_error) << ", " << fmt(lv.cpu_seconds, "%.3f") << " CPU s per run\n";
        });
    std::cout << table(r);
    if (o.output.empty()) return 0;
    io::write_text_atomic(o.output, tools::convergence_to_json(r));
    if (!g.quiet) std::cerr << "ararat: report: " << o.output << "\n";
    if (o.plot.empty()) return 0;
    const std::string why = run_plot_script(o.output, o.plot);
    if (why.empty()) {
        if (!g.quiet) std::cerr << "ararat: plot: " << o.plot << "\n";
    } else {
        std::cerr << "ararat: warning: no plot: " << why << "; the report is in " << o.output
                  << " (docs/tools.md: the plot by hand)\n";
    }
    return 0;
}

}  // namespace

Action add_convergence(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<ConvergenceCliOptions>();
    app.description(
        "Run a job at increasing ray counts, several seeds each, against a known answer: per count\n"
        "the RMS error over every view and band, the RMS of the reported standard errors, their\n"
        "ratio (near 1 when the error bars are honest), and the CPU and wall seconds of tracing\n"
        "(docs/tools.md). The scene is read and built once; nothing the job names is written.\n"
        "Examples:\n"
        "  ararat convergence data/examples/plane/job.toml --reference 0.3\n"
        "  ararat convergence data/examples/disc/job.toml --reference data/examples/disc/reference.txt \\\n"
        "      --replicates 8 -o out/disc_convergence.json --plot out/disc_convergence.png");
    app.add_option("job", o->job, "job file (TOML; brf or albedo sensor)")->required();
    app.add_option("--reference", o->reference,
                   "the exact value of every view and band (a number), or a file: a results JSON\n"
                   "(docs/results.md) or a text table 'ZENITH AZIMUTH VALUE...' per view (docs/tools.md)")
        ->required();
    app.add_option("--rays", o->rays,
                   "rays per view of each level, e.g. 1000,4000,16000 (default: rays_per_view/16, /8, /4,\n"
                   "/2 and rays_per_view)");
    app.add_option("--replicates", o->replicates, "independent runs (seeds) per level (default 4)")
        ->check(CLI::Range(1, 100000));
    app.add_option("--threads", o->threads, "worker threads (default: all cores); results do not depend on it")
        ->check(CLI::Range(1, 1024));
    app.add_option("--set", o->sets, "override a job field, e.g. --set sun.zenith_deg=45 (repeatable)")->take_all();
    app.add_option("-o,--output", o->output, "write the report as JSON (docs/tools.md)");
    app.add_option("--plot", o->plot,
                   "also draw log-log plots of the RMS error against rays and CPU seconds, with the\n"
                   "1/sqrt(N) line, into this PNG (scripts/plot_convergence.py, matplotlib; needs -o)");
    return [o, &g] { return run_convergence_cmd(*o, g); };
}

}  // namespace ararat::cli
