# the only library that talks to MuJoCo and EGL: the world, renderer, arm, head, the one
# servo loop, and the scenarios (scenarios/, one file each). Scenarios and laws register
# themselves from their files' initialisers, so their libraries are linked whole: a
# static link would otherwise drop every file nothing refers to
# every source here and under scenarios/ and image_perturbations/: a new scenario or image
# perturbation is one new file
file(GLOB harness_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/image_perturbations/*.cc)
add_library(servobench_harness ${harness_sources})
add_library(servobench::harness ALIAS servobench_harness)
target_include_directories(servobench_harness PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench>)
set_target_properties(servobench_harness PROPERTIES EXPORT_NAME harness)
target_compile_definitions(servobench_harness
  PRIVATE SERVOBENCH_MODELS_DIR="${SERVOBENCH_MODELS_DIR}")
target_link_libraries(servobench_harness
  PUBLIC "$<LINK_LIBRARY:WHOLE_ARCHIVE,servobench_controllers>" servobench::perception servobench::config Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
