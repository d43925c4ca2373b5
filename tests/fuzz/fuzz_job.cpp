// libFuzzer target: the job loader (TOML through toml++, schema, ranges). Contract: any input
// either throws ararat::Error ("file:line: message") or yields a job that validate_job accepts
// and that job_to_json echoes as valid JSON; never a crash, a hang or another exception.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/io/job.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    fuzz_isolate();
    // files a job may name (relative to the job's folder, the empty fuzz folder)
    std::FILE* f = std::fopen("s.obj", "w");
    if (f) { std::fputs("v 0 0 1\nv 0 0 0\nplane -2 -1\n", f); std::fclose(f); }
    f = std::fopen("m.matlib", "w");
    if (f) { std::fputs("srm soil 0.3\n", f); std::fclose(f); }
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    ararat::io::JobSpec j;
    try {
        j = ararat::io::parse_job(text, "fuzz.toml");
    } catch (const ararat::Error&) {
        return 0;
    }
    ararat::io::validate_job(j);  // an accepted job must be valid: a throw here is a finding
    const auto echo = nlohmann::json::parse(ararat::io::job_to_json(j));
    if (!echo.is_object()) std::abort();
    return 0;
}
