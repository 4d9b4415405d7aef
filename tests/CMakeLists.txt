# GoogleTest suites mirroring the source folders; each test runs in its own process
# (gtest_discover_tests), which also gives each its own EGL context.
include(GoogleTest)

add_library(servobench_test_util INTERFACE)
target_include_directories(servobench_test_util INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(servobench_test_util INTERFACE
  SERVOBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SERVOBENCH_TEST_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models"
  SERVOBENCH_MODELS_DIR="${SERVOBENCH_MODELS_DIR}")

# each build's tests write their scratch files under its own folder (GoogleTest's
# TempDir() reads TEST_TMPDIR), so that two checkouts' suites on one machine never share
# a file
set(SERVOBENCH_TEST_TMPDIR "${CMAKE_CURRENT_BINARY_DIR}/tmp/")
file(MAKE_DIRECTORY "${SERVOBENCH_TEST_TMPDIR}")

function(servobench_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE servobench_test_util GTest::gtest GTest::gtest_main
                        ${SERVOBENCH_TEST_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300 ENVIRONMENT "TEST_TMPDIR=${SERVOBENCH_TEST_TMPDIR}")
endfunction()

set(SERVOBENCH_TEST_LIBS servobench::geometry)
servobench_test(geometry_test geometry/path_test.cc geometry/pinhole_test.cc geometry/spatial_test.cc)

set(SERVOBENCH_TEST_LIBS servobench::controllers)
servobench_test(controllers_test
  controllers/blob_interaction_test.cc
  controllers/classic_laws_test.cc
  controllers/law_test.cc
  controllers/projection_servo_test.cc
  controllers/tcp_servo_test.cc)

set(SERVOBENCH_TEST_LIBS servobench::perception)
servobench_test(perception_test perception/blobs_test.cc perception/dlt_test.cc
  perception/dots_test.cc perception/half_ellipse_test.cc perception/pose_test.cc perception/shape_ar_test.cc perception/stereo_test.cc
  perception/windowed_blobs_test.cc)

set(SERVOBENCH_TEST_LIBS servobench::harness mujoco::mujoco)
servobench_test(harness_test
  harness/arm_test.cc
  harness/calibration_test.cc
  harness/camera_projection_test.cc
  harness/cuboid_model_test.cc
  harness/dots_test.cc
  harness/episode_test.cc
  harness/head_tasks_test.cc
  harness/head_windows_test.cc
  harness/head_test.cc
  harness/model_test.cc
  harness/peg_perception_test.cc
  harness/perturbation_test.cc
  harness/pliers_perception_test.cc
  harness/renderer_test.cc)

set(SERVOBENCH_TEST_LIBS servobench::bench nlohmann_json::nlohmann_json)
servobench_test(bench_test bench/compare_test.cc bench/extension_test.cc bench/external_test.cc bench/plugin_test.cc bench/render_cli_test.cc
  bench/reliability_test.cc bench/run_cli_test.cc bench/summary_test.cc bench/sweep_test.cc)
target_compile_definitions(bench_test PRIVATE SERVOBENCH_EXECUTABLE="$<TARGET_FILE:servobench>")
add_dependencies(bench_test servobench)

# a real single-node Slurm, started by the test itself (as root; see tests/slurm/): the
# job array equals a local sweep, and a cancelled task's rerun completes its episodes
add_test(NAME slurm.ArrayEqualsLocalAndACancelledTaskReruns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh $<TARGET_FILE:servobench>
          ${SERVOBENCH_TEST_TMPDIR}slurm)
set_tests_properties(slurm.ArrayEqualsLocalAndACancelledTaskReruns PROPERTIES TIMEOUT 600)

# several hundred mutated specs (tests/fuzz/corpus): each refused with one line and exit 2,
# leaving nothing, or run to completion; none crashes, hangs or leaves partial output
add_test(NAME fuzz.EveryMutatedSpecIsRefusedInOneLineOrRuns
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_specs.py $<TARGET_FILE:servobench>
          ${SERVOBENCH_TEST_TMPDIR}fuzz)
set_tests_properties(fuzz.EveryMutatedSpecIsRefusedInOneLineOrRuns PROPERTIES TIMEOUT 600)

# external controllers that hang, fork, daemonise, log, flood and exit, through one sweep:
# every episode recorded as it should be, and no process of theirs left (tests/soak/)
add_test(NAME soak.ExternalControllersLeaveNothingBehind
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak/soak_test.sh $<TARGET_FILE:servobench> ${SERVOBENCH_TEST_TMPDIR}soak)
set_tests_properties(soak.ExternalControllersLeaveNothingBehind PROPERTIES TIMEOUT 400)

# plug-ins for the --plugin tests: symbols resolve against the servobench executable
set(test_plugin_kinds good wrong_abi clash not_a_plugin exits)
foreach(kind IN LISTS test_plugin_kinds)
  list(FIND test_plugin_kinds ${kind} index)
  math(EXPR number "${index} + 1")
  add_library(test_plugin_${kind} MODULE plugins/test_plugins.cc)
  target_compile_definitions(test_plugin_${kind} PRIVATE TEST_PLUGIN=${number})
  target_include_directories(test_plugin_${kind} PRIVATE ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(test_plugin_${kind} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  add_dependencies(bench_test test_plugin_${kind})
endforeach()
target_compile_definitions(bench_test PRIVATE SERVOBENCH_TEST_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# the installed package and the out-of-tree example controller built against it
add_test(NAME install.AnOutOfTreePluginBuildsAgainstThePackageAndRuns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_BINARY_DIR} ${SERVOBENCH_TEST_TMPDIR}install)
set_tests_properties(install.AnOutOfTreePluginBuildsAgainstThePackageAndRuns PROPERTIES TIMEOUT 300)
