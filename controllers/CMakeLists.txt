# control laws, interaction matrices, feature types, the camera model and the spatial
# algebra they share: Eigen only
add_library(servobench_controllers
  blob2d.cc
  blob3d.cc
  controller.cc
  pinhole.cc
  projection_servo.cc
  register.cc
  spatial.cc
  tcp_servo.cc
)
add_library(servobench::controllers ALIAS servobench_controllers)
target_include_directories(servobench_controllers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(servobench_controllers PUBLIC Eigen3::Eigen)
