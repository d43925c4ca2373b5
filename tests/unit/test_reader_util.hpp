#pragma once
// Shared helpers of the scene-reader tests: a temporary folder and error-message checks.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "ararat/core/error.hpp"
#include "ararat/io/scene_reader.hpp"
#include "catch.hpp"

namespace reader_test {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed at scope exit.
struct TempDir {
    fs::path path;
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "ararat_reader_XXXXXX").string();
        char* p = mkdtemp(tmpl.data());
        REQUIRE(p != nullptr);
        path = p;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    /// Writes `content` to path/name (creating folders); returns the full path.
    std::string write(const std::string& name, std::string_view content) const {
        const fs::path f = path / name;
        fs::create_directories(f.parent_path());
        std::ofstream(f, std::ios::binary) << content;
        return f.string();
    }
    std::string operator/(const std::string& name) const { return (path / name).string(); }
};

/// Runs f, which must throw an ararat::Error whose what() starts with `prefix` and contains
/// `fragment`.
template <class F>
void require_error(F&& f, const std::string& prefix, const std::string& fragment = "") {
    try {
        f();
    } catch (const ararat::Error& e) {
        const std::string w = e.what();
        INFO("what(): " << w);
        CHECK(w.rfind(prefix, 0) == 0);
        CHECK(w.find(fragment) != std::string::npos);
        return;
    }
    FAIL("no ararat::Error thrown; expected '" << prefix << fragment << "'");
}

inline ararat::io::SceneDescription parse(std::string_view text, bool require_materials = true) {
    ararat::io::ReadOptions o;
    o.require_materials = require_materials;
    return ararat::io::parse_scene_text(text, "t.obj", o);
}

/// parse_scene_text must fail with "t.obj:LINE: ..." containing fragment.
inline void require_parse_error(std::string_view text, int line, const std::string& fragment = "") {
    require_error([&] { parse(text); }, "t.obj:" + std::to_string(line) + ": ", fragment);
}

}  // namespace reader_test
