# libFuzzer targets for the scene-io readers (configure with -DARARAT_FUZZ=ON and clang; see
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
