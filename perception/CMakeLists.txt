# image -> features: OpenCV and Eigen, no MuJoCo
add_library(servobench_perception pinhole.cc)
add_library(servobench::perception ALIAS servobench_perception)
target_include_directories(servobench_perception PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(servobench_perception PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
