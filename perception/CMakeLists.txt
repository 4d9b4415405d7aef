# image -> features: OpenCV and geometry/, no MuJoCo and nothing of controllers/
file(GLOB perception_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servobench_perception ${perception_sources})
add_library(servobench::perception ALIAS servobench_perception)
target_include_directories(servobench_perception PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench> ${OpenCV_INCLUDE_DIRS})
set_target_properties(servobench_perception PROPERTIES EXPORT_NAME perception)
target_link_libraries(servobench_perception
  PUBLIC servobench::geometry servobench::config Eigen3::Eigen ${OpenCV_LIBS})
