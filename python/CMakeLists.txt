# `import servobench`: the pybind11 module _servobench (module.cc) and the package around it
# (servobench/), built into build/python/servobench and installed where the prefix's Python
# finds it (PREFIX/lib/python3.X/dist-packages: /usr/local's is on Debian's sys.path).
# Built when pybind11 (Debian's pybind11-dev) is found; the rest of the project needs none.
set(PYBIND11_FINDPYTHON ON)
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, whose numpy, pandas and pytest the package and its tests use
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "servobench: pybind11 not found; the Python module is not built")
  set(SERVOBENCH_PYTHON_MODULE OFF PARENT_SCOPE)
  return()
endif()
set(SERVOBENCH_PYTHON_MODULE ON PARENT_SCOPE)

set(package_dir ${CMAKE_BINARY_DIR}/python/servobench)
pybind11_add_module(_servobench module.cc)
target_link_libraries(_servobench PRIVATE servobench::bench)
set_target_properties(_servobench PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
# the package's Python files next to the module, copied on every build (a new file is
# found by the glob's CONFIGURE_DEPENDS)
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/servobench/*.py)
add_custom_target(servobench_python_package ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${package_dir}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${package_sources} ${package_dir}
  COMMENT "servobench: the Python package into ${package_dir}")
add_dependencies(_servobench servobench_python_package)

set(SERVOBENCH_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "where `cmake --install` puts the servobench package, under the prefix")
install(TARGETS _servobench LIBRARY DESTINATION ${SERVOBENCH_PYTHON_INSTALL_DIR}/servobench COMPONENT python)
install(FILES ${package_sources} DESTINATION ${SERVOBENCH_PYTHON_INSTALL_DIR}/servobench COMPONENT python)
