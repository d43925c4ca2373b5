// libFuzzer target: the extended-Wavefront reader and the scene statistics. Any input must
// either parse or throw ararat::Error; anything else (crash, sanitizer report, other exception,
// hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    fuzz_isolate();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    for (bool require : {false, true}) {
        ararat::io::ReadOptions o;
        o.require_materials = require;
        try {
            const ararat::io::SceneDescription d =
                ararat::io::parse_scene_text(text, "fuzz.obj", o);
            // small budget: exercises both the exact and the per-group paths
            (void)ararat::io::compute_scene_stats(d, 2000);
        } catch (const ararat::Error&) {
        }
    }
    return 0;
}
