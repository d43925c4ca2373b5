# libFuzzer targets for the scene-io readers and the job loader (configure with -DARARAT_FUZZ=ON and clang; see
# scripts/fuzz). The scene_io sources are compiled directly into each target so that the
# fuzzer's coverage instrumentation and ASan/UBSan see the parsers themselves.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "ARARAT_FUZZ: libFuzzer needs clang (configure with CMAKE_CXX_COMPILER=clang++); fuzz targets skipped")
  return()
endif()
file(GLOB _scene_io_src CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/libararat/src/scene_io/*.cpp)
foreach(_t fuzz_scene fuzz_matlib)
  add_executable(${_t} ${CMAKE_CURRENT_SOURCE_DIR}/${_t}.cpp ${_scene_io_src})
  target_include_directories(${_t} PRIVATE ${CMAKE_SOURCE_DIR}/libararat/include)
  target_compile_features(${_t} PRIVATE cxx_std_20)
  target_compile_options(${_t} PRIVATE -g -O1 -fno-omit-frame-pointer
                         -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${_t} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${_t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()

# The job loader: job_loader.cpp compiled in (toml++ and nlohmann are header-only here).
add_executable(fuzz_job ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_job.cpp ${CMAKE_SOURCE_DIR}/libararat/src/job/job_loader.cpp)
target_include_directories(fuzz_job PRIVATE ${CMAKE_SOURCE_DIR}/libararat/include)
target_link_libraries(fuzz_job PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
target_compile_features(fuzz_job PRIVATE cxx_std_20)
target_compile_options(fuzz_job PRIVATE -g -O1 -fno-omit-frame-pointer
                       -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(fuzz_job PRIVATE -fsanitize=fuzzer,address,undefined)
set_target_properties(fuzz_job PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
