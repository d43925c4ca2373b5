# ararat::core — the public headers (std-only): everything under include/ararat; the io/ image/
# tools/ adapters' implementations live in src/ and link their heavy dependencies PRIVATE.
# It links ararat_platform (below) for the operating-system calls that the headers declare.
add_library(ararat_core INTERFACE)
add_library(ararat::core ALIAS ararat_core)
target_include_directories(ararat_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(ararat_core INTERFACE cxx_std_20)
# Consumers of the headers need the GCC 12 SLP work-around too (see the top-level probe).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT ARARAT_CXX_VECTOR_ROUNDING_OK)
  target_compile_options(ararat_core INTERFACE -fno-tree-slp-vectorize)
endif()

# ararat_platform: the operating-system calls behind plain functions that the std-only headers
# declare (src/platform: huge-page allocation for accel/huge_pages.hpp). Linked by ararat::core,
# so that every user of the headers gets it.
add_library(ararat_platform STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/platform/huge_pages.cpp)
target_include_directories(ararat_platform PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(ararat_platform PRIVATE cxx_std_20)
target_compile_options(ararat_platform PRIVATE ${ARARAT_WARNINGS})
set_target_properties(ararat_platform PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(ararat_core INTERFACE ararat_platform)

# Internal header-only libraries: private headers under src/ shared by the adapters, apps and
# tests, which may include third-party headers (no header under include/ does).
# Consumers include them by folder ("parallel/parallel_tbb.hpp", "bench/ray_sets.hpp").
#   ararat::parallel  the oneTBB accel::Executor and integrator ParallelFor (src/parallel)
#   ararat::bench     the benchmark helpers of `ararat bench` and tests/bench (src/bench)
add_library(ararat_parallel INTERFACE)
add_library(ararat::parallel ALIAS ararat_parallel)
target_include_directories(ararat_parallel INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ararat_parallel INTERFACE ararat::core TBB::tbb)
add_library(ararat_bench INTERFACE)
add_library(ararat::bench ALIAS ararat_bench)
target_link_libraries(ararat_bench INTERFACE ararat::parallel)

# Adapter libraries: one per folder of src/, created when the folder has sources.
#   ararat_adapter(<name> <folder> [deps...])  -> target ararat_<name>, alias ararat::<name>
function(ararat_adapter name folder)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${folder}/*.cpp)
  list(REMOVE_ITEM _src ${ARARAT_STD_ONLY_SOURCES})   # built in their own targets (below)
  if(NOT _src)
    return()
  endif()
  add_library(ararat_${name} STATIC ${_src})
  add_library(ararat::${name} ALIAS ararat_${name})
  target_link_libraries(ararat_${name} PUBLIC ararat::core PRIVATE ${ARGN})
  target_compile_options(ararat_${name} PRIVATE ${ARARAT_WARNINGS})
  set_target_properties(ararat_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(ARARAT_ADAPTERS ${ARARAT_ADAPTERS} ararat::${name} PARENT_SCOPE)
endfunction()

set(ARARAT_ADAPTERS "")
# hipl: the HIPL (HIPS) image reader and writer, src/image/hipl.cpp. It needs the standard
# library only, so it is its own target, built with or without ARARAT_WITH_HEAVY, and left out
# of ararat_image's sources; ararat_image links it and hands .hips files to it.
set(ARARAT_STD_ONLY_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/image/hipl.cpp)
add_library(ararat_hipl STATIC ${ARARAT_STD_ONLY_SOURCES})
add_library(ararat::hipl ALIAS ararat_hipl)
target_link_libraries(ararat_hipl PUBLIC ararat::core)
target_compile_options(ararat_hipl PRIVATE ${ARARAT_WARNINGS})
set_target_properties(ararat_hipl PROPERTIES POSITION_INDEPENDENT_CODE ON)
list(APPEND ARARAT_ADAPTERS ararat::hipl)
# scene_io: the extended-Wavefront and material-library readers (std only).
ararat_adapter(scene_io scene_io)
# job: job loader (toml++), results writer (nlohmann-json), scene building, render loop (oneTBB).
ararat_adapter(job job tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json ararat::parallel ararat::hipl $<TARGET_NAME_IF_EXISTS:ararat_scene_io>
               $<TARGET_NAME_IF_EXISTS:ararat_image>)
if(ARARAT_WITH_HEAVY)
  find_package(OpenImageIO 2.4 REQUIRED CONFIG)
  # Debian's OIIO targets list /usr/include/opencv4, which does not exist (docs/build.md).
  foreach(_p INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(_v OpenImageIO::OpenImageIO ${_p})
    if(_v)
      list(FILTER _v EXCLUDE REGEX "opencv4")
      set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_p} "${_v}")
    endif()
  endforeach()
  find_package(GDAL 3.6 REQUIRED CONFIG)
  ararat_adapter(image image OpenImageIO::OpenImageIO)
  target_link_libraries(ararat_image PUBLIC ararat::hipl)
  ararat_adapter(gdal gdal GDAL::GDAL ararat::hipl)
  file(GLOB _vtk_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/vtk/*.cpp)
  if(_vtk_src)
    # vtk: `ararat export` (XML PolyData / multiblock), `ararat preview` (offscreen OpenGL through
    # X: Debian's VTK 9.1 has neither OSMesa nor EGL; X11 for the display probe).
    set(_vtk_modules CommonCore CommonDataModel FiltersCore IOXML IOImage RenderingCore RenderingOpenGL2
                     RenderingAnnotation RenderingFreeType)
    find_package(VTK 9.1 REQUIRED COMPONENTS ${_vtk_modules})
    find_package(X11 REQUIRED)
    list(TRANSFORM _vtk_modules PREPEND VTK:: OUTPUT_VARIABLE _vtk_targets)
    ararat_adapter(vtk vtk ${_vtk_targets} X11::X11)
    # Without the object factories' auto-initialisation vtkRenderWindow::New() returns null.
    vtk_module_autoinit(TARGETS ararat_vtk MODULES ${_vtk_targets})
  endif()
  file(GLOB _cgal_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cgal/*.cpp)
  if(_cgal_src)
    find_package(CGAL 5.5 REQUIRED)
    ararat_adapter(cgal cgal CGAL::CGAL)   # -frounding-math stays inside this target
  endif()
endif()
if(TARGET ararat_job)
  target_compile_definitions(ararat_job PRIVATE ARARAT_HAVE_IMAGE=$<BOOL:$<TARGET_EXISTS:ararat_image>>
                             ARARAT_HAVE_GDAL=$<BOOL:$<TARGET_EXISTS:ararat_gdal>>)
  if(TARGET ararat_gdal)
    target_link_libraries(ararat_job PUBLIC ararat_gdal)
  endif()
  # The source commit recorded in every result's provenance, refreshed at each build.
  set(_gen ${CMAKE_BINARY_DIR}/generated)
  add_custom_target(ararat_git_commit
    COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${_gen}/ararat_git_commit.h
            -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake
    BYPRODUCTS ${_gen}/ararat_git_commit.h
    COMMENT "" VERBATIM)
  add_dependencies(ararat_job ararat_git_commit)
  target_include_directories(ararat_job PRIVATE ${_gen})
endif()
set(ARARAT_ADAPTERS ${ARARAT_ADAPTERS} PARENT_SCOPE)
