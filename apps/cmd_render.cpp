// `ararat render JOB.toml [--set k=v]... [--threads N] [--seed S] [-o result.json] [--partial]`
#include <csignal>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "commands.hpp"

namespace ararat::cli {

namespace {
/// A TOML basic string holding s (for --set values built from flags).
std::string toml_string(const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') q += '\\';
        q += c;
    }
    return q + "\"";
}

/// A one-line progress bar on stderr, redrawn at most every 0.1 s.
class ProgressBar {
public:
    void operator()(double f) {
        const auto now = std::chrono::steady_clock::now();
        std::lock_guard<std::mutex> lock(m_);
        if (f < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
        last_ = now;
        const int width = 40, filled = int(f * width + 0.5);
        std::fprintf(stderr, "\r[%s%s] %5.1f%%", std::string(std::size_t(filled), '#').c_str(),
                     std::string(std::size_t(width - filled), ' ').c_str(), 100.0 * f);
        if (f >= 1.0) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    }

private:
    std::mutex m_;
    std::chrono::steady_clock::time_point last_{};
};

/// SIGINT / SIGTERM during a render: the render loop sees the flag before its next chunk of
/// samples and stops within about a second (a second signal ends the program at once).
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) {
    if (g_stop.exchange(true)) {
        std::signal(sig, SIG_DFL);
        std::raise(sig);
        return;
    }
    g_signal.store(sig);
}
}  // namespace

Action add_render(CLI::App& app, const GlobalOptions& g) {
    struct Opts {
        std::string job;
        std::vector<std::string> sets;
        int threads = 0;
        long long seed = -1;
        std::string output;
        std::string dump_rays;
        bool partial = false;
    };
    auto o = std::make_shared<Opts>();
    app.description(
        "Run a job file (TOML, docs/job.md): reads the scene, traces, writes the results JSON\n"
        "(docs/results.md: every estimate with its standard error) and images. Relative paths in\n"
        "the job file are read from its folder; paths given here (-o, --set) from the current one.\n"
        "Example:\n"
        "  ararat render data/examples/plane/job.toml --set sun.zenith_deg=45 -o out.json");
    app.add_option("job", o->job, "job file (TOML)")->required();
    app.add_option("--set", o->sets, "override a job field, e.g. --set sampling.rays_per_view=1e5 (repeatable)")
        ->take_all();
    app.add_option("--threads", o->threads, "worker threads (default: all cores); results do not depend on it")
        ->check(CLI::Range(1, 1024));
    app.add_option("--seed", o->seed, "random seed (same as --set sampling.seed=S)")->check(CLI::NonNegativeNumber);
    app.add_option("-o,--output", o->output, "results JSON (same as --set output.json=FILE)");
    app.add_option("--dump-rays", o->dump_rays,
                   "record the render's rays into DIR/rays_render_{closest,shadow}.bin for\n"
                   "`ararat bench --load-rays DIR --raysets render_closest,render_shadow` (one thread)");
    app.add_flag("--partial", o->partial,
                 "when stopped by SIGINT (Ctrl-C) or SIGTERM, write what was finished, marked\n"
                 "\"partial\": true in the results (default: write nothing); the exit status is 130/143 either way");
    return [o, &g]() {
        std::vector<std::string> sets = o->sets;
        auto set_given = [&](const std::string& key) {
            for (const auto& s : o->sets)
                if (s.rfind(key + "=", 0) == 0) return true;
            return false;
        };
        // one value per field: a flag and a --set of the same field would silently drop one
        if (o->seed >= 0 && set_given("sampling.seed"))
            throw CLI::ValidationError("--seed", "give either --seed or --set sampling.seed, not both");
        if (!o->output.empty() && set_given("output.json"))
            throw CLI::ValidationError("-o", "give either -o or --set output.json, not both");
        if (o->seed >= 0) sets.push_back("sampling.seed=" + std::to_string(o->seed));
        if (!o->output.empty()) sets.push_back("output.json=" + toml_string(o->output));
        io::JobSpec job = io::load_job(o->job, sets);
        io::RunOptions ro;
        ro.threads = o->threads;
        ro.command_line = g.command_line;
        ro.dump_rays_dir = o->dump_rays;
        ProgressBar bar;
        if (!g.quiet && stderr_is_terminal()) ro.progress = [&bar](double f) { bar(f); };
        ro.warn = [&g](const std::string& w) {
            if (!g.quiet) std::cerr << "ararat: warning: " << w << "\n";
        };
        ro.stop = &g_stop;
        ro.partial = o->partial;
        g_stop.store(false);
        std::signal(SIGINT, on_stop_signal);
        std::signal(SIGTERM, on_stop_signal);
        struct Restore {  // the default handlers again after the render, however it ends
            ~Restore() {
                std::signal(SIGINT, SIG_DFL);
                std::signal(SIGTERM, SIG_DFL);
            }
        } restore;
        io::RunResult r;
        try {
            r = io::run_job(job, ro);
        } catch (const Interrupted& e) {
            std::cerr << "ararat: stopped by signal " << g_signal.load() << ": " << e.message()
                      << " (--partial writes what was finished)\n";
            return 128 + g_signal.load();
        }
        if (r.partial) {
            std::cerr << "ararat: stopped by signal " << g_signal.load() << ": partial results ("
                      << r.stats.camera_paths << " camera paths)"
                      << (job.output.json.empty() ? "" : " in " + job.output.json) << "\n";
            if (job.output.json.empty()) std::cout << io::results_to_json(r);
            return 128 + g_signal.load();
        }
        if (!g.quiet) {
            std::cerr << "ararat: " << r.views.size() << " view(s), " << r.stats.camera_paths << " camera paths, "
                      << r.stats.rays_traced + r.stats.shadow_rays << " rays in " << r.stats.seconds << " s ("
                      << r.stats.threads << " threads)\n";
            if (!job.output.json.empty()) std::cerr << "ararat: results: " << job.output.json << "\n";
            for (const auto& v : r.views)  // the files actually written (one per view for brf maps)
                if (!v.image.empty()) std::cerr << "ararat: image: " << v.image << "\n";
        }
        if (job.output.json.empty()) std::cout << io::results_to_json(r);
        return 0;
    };
}

}  // namespace ararat::cli
