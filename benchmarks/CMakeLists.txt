# `servobench bench`: the stage and episode benchmarks (Google Benchmark). They name the
# scenarios, laws and scenes they time, so they sit above the command line's library
# (bench/), which names none
file(GLOB benchmarks_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servobench_benchmarks ${benchmarks_sources})
target_include_directories(servobench_benchmarks PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(servobench_benchmarks PUBLIC servobench::bench PRIVATE benchmark::benchmark)
# the protocol-2 round trip's Python law imports the source tree's python/servobench_client.py
target_compile_definitions(servobench_benchmarks PRIVATE SERVOBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
