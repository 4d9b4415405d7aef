# control laws and their interaction matrices, twist laws and TCP-increment laws, on
# geometry/ and config/, and perception/ (OpenCV: the image laws' images, the position-based
# law's pose from points)
# every source here: a new law is one new file
file(GLOB controllers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servobench_controllers ${controllers_sources})
add_library(servobench::controllers ALIAS servobench_controllers)
target_include_directories(servobench_controllers PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench>)
set_target_properties(servobench_controllers PROPERTIES EXPORT_NAME controllers)
target_link_libraries(servobench_controllers
  PUBLIC servobench::geometry servobench::config servobench::perception Eigen3::Eigen)
