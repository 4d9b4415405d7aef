# the servobench command line
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(servobench_bench ${bench_sources})
# the default sweep spec, embedded so that an installed servobench runs it anywhere
file(READ ${PROJECT_SOURCE_DIR}/specs/default.json SERVOBENCH_DEFAULT_SPEC)
string(STRIP "${SERVOBENCH_DEFAULT_SPEC}" SERVOBENCH_DEFAULT_SPEC)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/specs/default.json)
configure_file(default_spec.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/bench/default_spec.h @ONLY)
target_include_directories(servobench_bench PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(servobench_bench PRIVATE
  SERVOBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SERVOBENCH_VERSION="${PROJECT_VERSION}")
add_library(servobench::bench ALIAS servobench_bench)
target_include_directories(servobench_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(servobench_bench
  PUBLIC "$<LINK_LIBRARY:WHOLE_ARCHIVE,servobench_harness>" nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE ${CMAKE_DL_LIBS})

# the command line: main.cc and its subcommands, one file each (bench/commands/), linked
# into the executable itself so that each file's registration is kept
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cc)
add_executable(servobench main.cc ${command_sources})
target_link_libraries(servobench PRIVATE servobench::bench servobench_benchmarks CLI11::CLI11)
# plug-ins (harness/plugin.h) resolve the registries and laws against the executable
set_target_properties(servobench PROPERTIES ENABLE_EXPORTS ON)
