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

# one suite per source folder, of every .cc in it: a new test (or a test-only law or
# scenario) is one new file. The
# libraries whose files register laws and scenarios are linked whole (harness/CMakeLists.txt)
function(servobench_folder_test folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cc)
  servobench_test(${folder}_test ${sources})
endfunction()

set(SERVOBENCH_TEST_LIBS servobench::geometry)
servobench_folder_test(geometry)
set(SERVOBENCH_TEST_LIBS "$<LINK_LIBRARY:WHOLE_ARCHIVE,servobench_controllers>")
servobench_folder_test(controllers)
set(SERVOBENCH_TEST_LIBS servobench::perception)
servobench_folder_test(perception)
set(SERVOBENCH_TEST_LIBS "$<LINK_LIBRARY:WHOLE_ARCHIVE,servobench_harness>" mujoco::mujoco)
servobench_folder_test(harness)
set(SERVOBENCH_TEST_LIBS servobench::bench nlohmann_json::nlohmann_json)
servobench_folder_test(bench)
target_compile_definitions(bench_test PRIVATE SERVOBENCH_EXECUTABLE="$<TARGET_FILE:servobench>")
add_dependencies(bench_test servobench)

# the command line with the test-only subcommands of tests/commands/ (one file each): a
# subcommand is a file that registers itself (bench/commands/subcommand.h)
file(GLOB servobench_command_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/commands/*.cc)
file(GLOB test_command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cc)
add_executable(servobench_test_commands ${PROJECT_SOURCE_DIR}/bench/main.cc ${servobench_command_sources}
               ${test_command_sources})
target_link_libraries(servobench_test_commands PRIVATE servobench::bench servobench_benchmarks CLI11::CLI11)
target_compile_definitions(bench_test PRIVATE
  SERVOBENCH_TEST_COMMANDS_EXECUTABLE="$<TARGET_FILE:servobench_test_commands>")
add_dependencies(bench_test servobench_test_commands)

# a real single-node Slurm, started by the test itself (as root; see tests/slurm/): the
# job array equals a local sweep, and a cancelled task's rerun completes its episodes
add_test(NAME slurm.ArrayEqualsLocalAndACancelledTaskReruns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh $<TARGET_FILE:servobench>
          ${SERVOBENCH_TEST_TMPDIR}slurm)
set_tests_properties(slurm.ArrayEqualsLocalAndACancelledTaskReruns PROPERTIES TIMEOUT 600)

# servobench report in a real headless Chromium: no console message, every number the
# page shows is its file's, the drill-down opens (tests/report/report_test.py)
add_test(NAME report.ThePageShowsTheSummarysNumbersInChromium
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report/report_test.py $<TARGET_FILE:servobench>
          ${SERVOBENCH_TEST_TMPDIR}report)
set_tests_properties(report.ThePageShowsTheSummarysNumbersInChromium PROPERTIES TIMEOUT 300)

# a folder whose every free-text field holds a script, reported and opened in Chromium:
# every script shown as text, none run, the page's Content-Security-Policy there; the same
# folder through report.py with its escaping undone fails those checks; a folder --out, a
# malformed summary or scorecard and a full disk are one line and exit 2 or 3, leaving nothing
# (its folder is made through the Python module: a Python law's name is one of the fields)
if(SERVOBENCH_PYTHON_MODULE)
  add_test(NAME report.AHostileFolderRunsNothingAndBadInputIsOneLine
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report/hostile_report_test.py $<TARGET_FILE:servobench>
            ${SERVOBENCH_TEST_TMPDIR}hostile_report)
  set_tests_properties(report.AHostileFolderRunsNothingAndBadInputIsOneLine PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
endif()

# the reproduce scripts write where --out says, not into the committed figures
add_test(NAME scripts.TheReproduceScriptsWriteWhereTheyAreTold
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/reproduce_out_test.sh ${CMAKE_BINARY_DIR}
          ${SERVOBENCH_TEST_TMPDIR}reproduce_out)
set_tests_properties(scripts.TheReproduceScriptsWriteWhereTheyAreTold PROPERTIES TIMEOUT 300)

# several hundred mutated specs (tests/fuzz/corpus): each refused with one line and exit 2,
# leaving nothing, or run to completion; none crashes, hangs or leaves partial output
add_test(NAME fuzz.EveryMutatedSpecIsRefusedInOneLineOrRuns
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_specs.py $<TARGET_FILE:servobench>
          ${SERVOBENCH_TEST_TMPDIR}fuzz)
set_tests_properties(fuzz.EveryMutatedSpecIsRefusedInOneLineOrRuns PROPERTIES TIMEOUT 600)

# the Python entry points (run, make, sweep, suite, collect, vector) and the report's inputs,
# mutated: each works or refuses in one line; none crashes, hangs, runs a command it was
# not allowed or leaves output behind (tests/fuzz/fuzz_python.py)
if(SERVOBENCH_PYTHON_MODULE)
  add_test(NAME fuzz.EveryMutatedPythonCallAndReportInputWorksOrRefusesInOneLine
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_python.py $<TARGET_FILE:servobench>
            ${SERVOBENCH_TEST_TMPDIR}fuzz_python)
  set_tests_properties(fuzz.EveryMutatedPythonCallAndReportInputWorksOrRefusesInOneLine PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
endif()

# every ```sh block of docs/ runs (its commands must succeed, or exit as annotated), and
# the scripts and subcommands its synopses name exist: the docs cannot drift from the code
add_test(NAME docs.EveryCommandTheDocsShowRuns
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/docs_commands_test.py ${PROJECT_SOURCE_DIR}
          ${CMAKE_BINARY_DIR} ${SERVOBENCH_TEST_TMPDIR}docs)
set_tests_properties(docs.EveryCommandTheDocsShowRuns PROPERTIES TIMEOUT 900)
add_test(NAME docs.TheDocsTestFailsOnDocsThatDrifted
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/docs_test_can_fail.py ${PROJECT_SOURCE_DIR}
          ${CMAKE_BINARY_DIR} ${SERVOBENCH_TEST_TMPDIR}docs_gate)

# external controllers that hang, fork, daemonise, log, flood and exit, through one sweep:
# every episode recorded as it should be, and no process of theirs left (tests/soak/)
add_test(NAME soak.ExternalControllersLeaveNothingBehind
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak/soak_test.sh $<TARGET_FILE:servobench> ${SERVOBENCH_TEST_TMPDIR}soak)
set_tests_properties(soak.ExternalControllersLeaveNothingBehind PROPERTIES TIMEOUT 400)

# plug-ins for the --plugin tests: symbols resolve against the servobench executable
set(test_plugin_kinds good wrong_abi clash not_a_plugin exits flag_clash)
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

# `import servobench` (python/), by pytest: records equal to the CLI's, in-process Python
# laws, sweeps into DataFrames (built where pybind11 is: python/CMakeLists.txt)
if(SERVOBENCH_PYTHON_MODULE)
  add_test(NAME python.TheModuleRunsAsTheCommandLineDoes
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider --basetemp=${SERVOBENCH_TEST_TMPDIR}python
            ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.TheModuleRunsAsTheCommandLineDoes PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SERVOBENCH_EXECUTABLE=$<TARGET_FILE:servobench>")
endif()

# the installed package and the out-of-tree example controller built against it
add_test(NAME install.AnOutOfTreePluginBuildsAgainstThePackageAndRuns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_BINARY_DIR} ${SERVOBENCH_TEST_TMPDIR}install)
set_tests_properties(install.AnOutOfTreePluginBuildsAgainstThePackageAndRuns PROPERTIES TIMEOUT 300)
