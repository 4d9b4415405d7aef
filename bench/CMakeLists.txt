# the servobench command line
add_library(servobench_bench
  compare.cc
  figures_command.cc
  merge.cc
  microbenchmarks.cc
  plugins.cc
  render_command.cc
  run_command.cc
  run_record.cc
  slurm.cc
  statistics.cc
  summary.cc
  record_store.cc
  sweep.cc
  sweep_spec.cc
  video.cc
)
target_compile_definitions(servobench_bench PRIVATE
  SERVOBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SERVOBENCH_VERSION="${PROJECT_VERSION}")
add_library(servobench::bench ALIAS servobench_bench)
target_include_directories(servobench_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(servobench_bench
  PUBLIC servobench::harness nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  PRIVATE benchmark::benchmark ${CMAKE_DL_LIBS})

add_executable(servobench main.cc)
target_link_libraries(servobench PRIVATE servobench::bench CLI11::CLI11)
# plug-ins (harness/plugin.h) resolve the registries and laws against the executable
set_target_properties(servobench PROPERTIES ENABLE_EXPORTS ON)
