#pragma once
/// \file
/// Library version: the one source of the version number. CMakeLists.txt reads it for
/// `project(VERSION)`, pyproject.toml for the Python package (keep the `kVersion = "X.Y.Z"` form).
namespace ararat {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace ararat
