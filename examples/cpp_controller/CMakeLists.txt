# An out-of-tree controller, built against the installed servobench package:
#   cmake -S examples/cpp_controller -B build-example -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-example
#   PREFIX/bin/servobench run --plugin build-example/libweighted_blob2d.so \
#       --controller weighted_blob2d --param controller.angle_weight=0.5 --out run.json
cmake_minimum_required(VERSION 3.22)
project(weighted_blob2d LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(servobench 0.1 CONFIG REQUIRED)

# a plug-in: a shared library the servobench executable loads (no servobench library is
# linked in: the executable has them, with the one set of registries)
add_library(weighted_blob2d MODULE weighted_blob2d.cc)
target_link_libraries(weighted_blob2d PRIVATE servobench::plugin)
