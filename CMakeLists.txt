cmake_minimum_required(VERSION 3.22)
project(servobench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SERVOBENCH_BUILD_TESTS "Build the GoogleTest suites" ON)

# Debian 12 packages: libmujoco-dev (2.2.2), libeigen3-dev, libopencv-dev,
# nlohmann-json3-dev, libegl-dev, libcli11-dev, libgtest-dev.
find_package(mujoco 2.2 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(CLI11 CONFIG REQUIRED)
find_package(benchmark REQUIRED)

# where the executable and the tests find models/ unless SERVOBENCH_MODELS is set
set(SERVOBENCH_MODELS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/models")

add_compile_options(-Wall -Wextra)

add_subdirectory(geometry)
add_subdirectory(config)
add_subdirectory(controllers)
add_subdirectory(perception)
add_subdirectory(harness)
add_subdirectory(bench)
add_subdirectory(benchmarks)

# what a plug-in builds against (harness/plugin.h): the headers and the header-only
# libraries they use, nothing to link, since the servobench executable that loads the
# plug-in already has every symbol and the one set of registries
add_library(servobench_plugin INTERFACE)
add_library(servobench::plugin ALIAS servobench_plugin)
target_include_directories(servobench_plugin INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench> ${OpenCV_INCLUDE_DIRS})
target_link_libraries(servobench_plugin INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
set_target_properties(servobench_plugin PROPERTIES EXPORT_NAME plugin)

# cmake --install build --prefix P: the libraries and their headers, the executable, the
# models and figures.py, and a package: find_package(servobench CONFIG) gives
# servobench::geometry, ::config, ::controllers, ::perception, ::harness and ::plugin
include(GNUInstallDirs)
add_subdirectory(python)
include(CMakePackageConfigHelpers)
install(TARGETS servobench_geometry servobench_config servobench_controllers servobench_perception
                servobench_harness servobench_plugin
        EXPORT servobenchTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(folder IN ITEMS geometry config controllers perception harness)
  install(DIRECTORY ${folder}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/servobench/${folder}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(TARGETS servobench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/servobench/models)
install(DIRECTORY suites/ DESTINATION ${CMAKE_INSTALL_DATADIR}/servobench/suites FILES_MATCHING PATTERN "*.json")
install(FILES scripts/figures.py scripts/report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/servobench)
install(EXPORT servobenchTargets NAMESPACE servobench:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/servobench)
configure_package_config_file(cmake/servobenchConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/servobenchConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/servobench)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/servobenchConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/servobenchConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/servobenchConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/servobench)

if(SERVOBENCH_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
