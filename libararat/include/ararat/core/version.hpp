#pragma once
/// \file
/// Library version (kept in step with CMakeLists.txt `project(VERSION)`).
namespace ararat {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace ararat
