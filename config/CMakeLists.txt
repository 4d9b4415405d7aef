# the bottom layer beside geometry/: configuration descriptions, their JSON, the one
# registry template and the one configuration exception
file(GLOB config_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(servobench_config ${config_sources})
add_library(servobench::config ALIAS servobench_config)
target_include_directories(servobench_config PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/servobench>)
set_target_properties(servobench_config PROPERTIES EXPORT_NAME config)
target_link_libraries(servobench_config PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
