# the bottom layer: the pinhole model, SE(3), projection matrices and triangulation,
# calibration types; Eigen only
file(GLOB geometry_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servobench_geometry ${geometry_sources})
add_library(servobench::geometry ALIAS servobench_geometry)
target_include_directories(servobench_geometry PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench>)
set_target_properties(servobench_geometry PROPERTIES EXPORT_NAME geometry)
target_link_libraries(servobench_geometry PUBLIC Eigen3::Eigen)
