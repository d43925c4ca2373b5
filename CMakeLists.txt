cmake_minimum_required(VERSION 3.20)   # Debian bookworm ships 3.25.1
# The version has one source, libararat/include/ararat/core/version.hpp (kVersion), read here and
# by pyproject.toml (scikit-build-core's regex provider) for the Python package's metadata.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/libararat/include/ararat/core/version.hpp _ararat_version_line
     REGEX "kVersion = \"[0-9]+\\.[0-9]+\\.[0-9]+\"")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" ARARAT_VERSION "${_ararat_version_line}")
if(NOT ARARAT_VERSION)
  message(FATAL_ERROR "no kVersion = \"X.Y.Z\" in libararat/include/ararat/core/version.hpp")
endif()
project(libararat VERSION ${ARARAT_VERSION} LANGUAGES CXX)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/libararat/include/ararat/core/version.hpp)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# `pip install .` (scikit-build-core sets SKBUILD) builds the module alone (pyproject.toml's
# build.targets), so a build folder it configures afresh has no tests and no benchmarks (their
# Catch2, Embree and google-benchmark need not be installed); a folder configured before keeps
# its values (scripts/setup's pip step reuses build/, tests and all).
if(SKBUILD)
  set(_ararat_extras_default OFF)
  if(NOT DEFINED CACHE{BUILD_TESTING})
    set(BUILD_TESTING OFF CACHE BOOL "Build the testing tree.")
  endif()
else()
  set(_ararat_extras_default ON)
endif()
# include(CTest) must come before find_package(CGAL) (CGAL would switch BUILD_TESTING off).
include(CTest)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(ARARAT_WITH_HEAVY   "Build the adapters that need OIIO/GDAL/VTK/CGAL" ON)
option(ARARAT_WITH_PYTHON  "Build the pybind11 module" ON)
option(ARARAT_SANITIZE     "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ARARAT_BENCH        "Build benchmarks (tests/bench; needs libembree-dev, google-benchmark)" ${_ararat_extras_default})
option(ARARAT_FUZZ         "Build libFuzzer targets (needs clang)" OFF)
option(ARARAT_NATIVE       "Compile for the build machine's CPU (-march=native): AVX2/AVX-512 node and primitive tests" ON)
option(ARARAT_PORTABLE     "Compile for any x86-64 CPU of level ARARAT_PORTABLE_ARCH instead of -march=native (wheels for other machines)" OFF)
set(ARARAT_PORTABLE_ARCH "x86-64-v2" CACHE STRING "-march of an ARARAT_PORTABLE build: x86-64 (SSE2), x86-64-v2 (SSE4.2, POPCNT), x86-64-v3 (AVX2, FMA), ...")

set(ARARAT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter)

# GCC 12.2 (Debian bookworm) miscompiles a vectorised double -> float -> double round trip: once
# the SLP vectoriser has turned both conversions into vector ones, match.pd folds
# (vector double)(vector float)x back to x, so code that rounds a Vec3d to Vec3r and widens it
# again in the same function sees the unrounded x, y (a Ray built from doubles and intersected in
# the same function had t off by ~1e-5 relative). Scalar conversions and clang are not affected.
# Probe the compiler and switch the SLP vectoriser off where it folds (tests/unit/
# test_geometry_robust.cpp keeps guards for both patterns).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-O2")
  check_cxx_source_runs([=[
    struct F2 { float x, y; };
    struct D2 { double x, y; };
    __attribute__((noinline)) void f(const D2& o, F2& s, D2& out) {
      const float a = float(o.x), b = float(o.y);
      s.x = a; s.y = b;
      out.x = double(a) * 2.0; out.y = double(b) * 2.0;
    }
    int main() {
      volatile double x = 0.1, y = 0.2;
      const D2 o{x, y}; F2 s; D2 out;
      f(o, s, out);
      return (out.x == double(float(0.1)) * 2.0 && out.y == double(float(0.2)) * 2.0) ? 0 : 1;
    }]=] ARARAT_CXX_VECTOR_ROUNDING_OK)
  unset(CMAKE_REQUIRED_FLAGS)
  if(NOT ARARAT_CXX_VECTOR_ROUNDING_OK)
    message(STATUS "GCC folds vector double->float->double round trips: adding -fno-tree-slp-vectorize")
    add_compile_options(-fno-tree-slp-vectorize)
  endif()
endif()
# -march=native for everything (library, apps, tests, benchmarks), so that the tests check the
# code that runs. -ffp-contract=off keeps the floating-point results those of the SSE2 build:
# GCC 12 contracts a*b+c into FMA even with -std=c++20, which would break the exact sign
# symmetry of the watertight triangle test's edge functions (u = cx*by - cy*bx) and the error
# bounds derived for separately rounded products.
# ARARAT_PORTABLE replaces -march=native by -march=${ARARAT_PORTABLE_ARCH} -mtune=generic (and
# keeps -ffp-contract=off): code that runs on every CPU of that level, for wheels built for other
# machines (docs/python.md: what it costs).
if(ARARAT_PORTABLE AND NOT ARARAT_FUZZ)
  include(CheckCXXCompilerFlag)
  string(MAKE_C_IDENTIFIER "ARARAT_HAVE_MARCH_${ARARAT_PORTABLE_ARCH}" _have_march)
  check_cxx_compiler_flag(-march=${ARARAT_PORTABLE_ARCH} ${_have_march})
  if(NOT ${_have_march})
    message(FATAL_ERROR "ARARAT_PORTABLE: the compiler does not take -march=${ARARAT_PORTABLE_ARCH}")
  endif()
  add_compile_options(-march=${ARARAT_PORTABLE_ARCH} -mtune=generic -ffp-contract=off)
  message(STATUS "ARARAT_PORTABLE: compiling with -march=${ARARAT_PORTABLE_ARCH} -mtune=generic")
elseif(ARARAT_NATIVE AND NOT ARARAT_FUZZ)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native ARARAT_HAVE_MARCH_NATIVE)
  if(ARARAT_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native -ffp-contract=off)
  endif()
endif()
if(ARARAT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(TBB REQUIRED)                     # oneTBB (libtbb-dev)
find_package(tomlplusplus REQUIRED)            # toml++ 3.3
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(libararat)
add_subdirectory(apps)
if(ARARAT_WITH_PYTHON)
  add_subdirectory(bindings/python)
endif()
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
