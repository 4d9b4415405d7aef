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
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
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

if(SERVOBENCH_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
