# the servobench command line
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(servobench_bench ${bench_sources})
target_compile_definitions(servobench_bench PRIVATE
  SERVOBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SERVOBENCH_VERSION="${PROJECT_VERSION}")
add_library(servobench::bench ALIAS servobench_bench)
target_include_directories(servobench_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(servobench_bench
  PUBLIC "$<LINK_LIBRARY:WHOLE_ARCHIVE,servobench_harness>" nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE benchmark::benchmark ${CMAKE_DL_LIBS})

add_executable(servobench main.cc)
target_link_libraries(servobench PRIVATE servobench::bench CLI11::CLI11)
# plug-ins (harness/plugin.h) resolve the registries and laws against the executable
set_target_properties(servobench PROPERTIES ENABLE_EXPORTS ON)
