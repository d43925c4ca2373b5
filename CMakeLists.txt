cmake_minimum_required(VERSION 3.20)   # Debian bookworm ships 3.25.1
project(libararat VERSION 0.1.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# include(CTest) must come before find_package(CGAL) (CGAL would switch BUILD_TESTING off).
include(CTest)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(ARARAT_WITH_HEAVY   "Build the adapters that need OIIO/GDAL/VTK/CGAL" ON)
option(ARARAT_WITH_PYTHON  "Build the pybind11 module" ON)
option(ARARAT_SANITIZE     "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ARARAT_BENCH        "Build benchmarks (tests/bench; needs libembree-dev, google-benchmark)" ON)
option(ARARAT_FUZZ         "Build libFuzzer targets (needs clang)" OFF)
option(ARARAT_TRACE_DOUBLE "Trace in double precision (Real = double)" OFF)

set(ARARAT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter)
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
