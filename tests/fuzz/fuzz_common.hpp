#pragma once
// Shared set-up of the libFuzzer targets: run in an empty folder so that `#include` / `mtllib`
// of relative names find nothing of the developer's, and no MATLIB.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

inline void fuzz_isolate() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "ararat_fuzz_XXXXXX").string();
    if (char* p = mkdtemp(tmpl.data())) {
        if (chdir(p) != 0) std::abort();
    }
    unsetenv("MATLIB");
}
