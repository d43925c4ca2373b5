#pragma once
// Internal to ararat::scene_io: what the object reader and the material-library reader share.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unordered_map>

#include "ararat/io/scene_description.hpp"
#include "ararat/io/scene_reader.hpp"

namespace ararat::io::detail {

/// The MATLIB search folder: `given` if non-empty, else $MATLIB (or "").
inline std::string matlib_folder(const std::string& given) {
    if (!given.empty()) return given;
    const char* e = std::getenv("MATLIB");
    return e ? std::string(e) : std::string();
}

/// Appends a warning unless kMaxWarnings are already kept (then one final notice).
inline void add_warning(SceneDescription& d, std::string msg) {
    if (d.warnings.size() < kMaxWarnings)
        d.warnings.push_back(std::move(msg));
    else if (d.warnings.size() == kMaxWarnings)
        d.warnings.push_back("further warnings suppressed");
}

/// Index of `path` in d.files, appending it.
inline std::uint32_t add_file(SceneDescription& d, const std::string& path) {
    d.files.push_back(path);
    return std::uint32_t(d.files.size() - 1);
}

/// Adds WHITE (index 0) and TRANSPARENT (index 1) when d has no materials yet.
void ensure_builtins(SceneDescription& d);

/// Name -> material index, kept in step with d.materials (which only grows).
class MaterialIndex {
public:
    std::uint32_t find(const SceneDescription& d, std::string_view name) {
        sync(d);
        const auto it = map_.find(std::string(name));
        return it == map_.end() ? kNone : it->second;
    }
    void sync(const SceneDescription& d) {
        for (; synced_ < d.materials.size(); ++synced_)
            map_.emplace(d.materials[synced_].name, std::uint32_t(synced_));
    }

private:
    std::unordered_map<std::string, std::uint32_t> map_;
    std::size_t synced_ = 0;
};

/// Parses material-library text. `display` names it in messages; file names inside resolve
/// from `base_dir` ("" = current directory), then `matlib_dir`.
void load_matlib_text(SceneDescription& d, std::string_view text, const std::string& display,
                      const std::string& base_dir, const std::string& matlib_dir);

/// Loads a library file (already resolved) unless that path was loaded before.
void load_matlib_file(SceneDescription& d, const std::string& resolved,
                      const std::string& matlib_dir, const std::string& err_file, int err_line);

}  // namespace ararat::io::detail
