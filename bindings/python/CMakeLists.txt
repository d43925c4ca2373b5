# pybind11 module `ararat._ararat` + the pure-Python package `ararat`.
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
file(GLOB _bind_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no -flto (docs/build.md: ~6 s of serial LTO link for no measured gain here).
pybind11_add_module(_ararat MODULE NO_EXTRAS ${_bind_src})
target_link_libraries(_ararat PRIVATE ararat::core ${ARARAT_ADAPTERS} TBB::tbb)
target_compile_options(_ararat PRIVATE ${ARARAT_WARNINGS})
target_compile_definitions(_ararat PRIVATE ARARAT_HAVE_GDAL=$<BOOL:$<TARGET_EXISTS:ararat_gdal>>
                           ARARAT_HAVE_VTK=$<BOOL:$<TARGET_EXISTS:ararat_vtk>>)

# In the build tree the package lives in <build>/python/ararat: the .py files are copied next
# to the module so that PYTHONPATH=<build>/python imports exactly what was built.
set(ARARAT_PY_BUILD_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
set_target_properties(_ararat PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARARAT_PY_BUILD_DIR}/ararat)
file(GLOB _py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ararat/*.py)
set(_py_out "")
foreach(_f ${_py_files})
  get_filename_component(_n ${_f} NAME)
  add_custom_command(OUTPUT ${ARARAT_PY_BUILD_DIR}/ararat/${_n}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_f} ${ARARAT_PY_BUILD_DIR}/ararat/${_n}
                     DEPENDS ${_f})
  list(APPEND _py_out ${ARARAT_PY_BUILD_DIR}/ararat/${_n})
endforeach()
add_custom_target(ararat_python_package ALL DEPENDS ${_py_out})
add_dependencies(_ararat ararat_python_package)
# For pip (pyproject.toml: install.components = ["python"]): the module goes next to the .py
# files, which scikit-build-core copies from bindings/python/ararat (wheel.packages).
install(TARGETS _ararat LIBRARY DESTINATION ararat COMPONENT python)
