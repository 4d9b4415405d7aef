# the only library that talks to MuJoCo and EGL
add_library(servobench_harness
  arm.cc
  blob_observation.cc
  calibration.cc
  camera.cc
  episode.cc
  head.cc
  head_calibration.cc
  head_task_inspection.cc
  head_task_optical_axis.cc
  head_task_pegs.cc
  head_tasks.cc
  renderer.cc
  scenes.cc
  world.cc
)
add_library(servobench::harness ALIAS servobench_harness)
target_include_directories(servobench_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(servobench_harness
  PRIVATE SERVOBENCH_MODELS_DIR="${SERVOBENCH_MODELS_DIR}")
target_link_libraries(servobench_harness
  PUBLIC servobench::controllers servobench::perception Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
