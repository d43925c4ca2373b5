// libFuzzer target: the material-library reader and the surface-material range check (every
// material is made "used" by a triangle so that the check runs on all of them).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    fuzz_isolate();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    ararat::io::SceneDescription d;
    try {
        // inputs that mention newmtl are read as Wavefront MTL (the reader keys on the name)
        const bool mtl = text.find("newmtl") != std::string_view::npos;
        ararat::io::parse_material_library_text(text, mtl ? "fuzz.mtl" : "fuzz.matlib", d);
        d.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
        for (std::uint32_t k = 0; k < d.materials.size(); ++k)
            d.triangles.push_back({{0, 1, 2}, {k, 0}});
        ararat::io::check_surface_materials(d);
    } catch (const ararat::Error&) {
    }
    return 0;
}
