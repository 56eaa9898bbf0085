# primscene_perception: the sensor-agnostic library. Never links MuJoCo or sim/.
add_library(primscene_perception
  src/core/config.cpp
  src/core/intrinsics.cpp
  src/core/rgbd_frame.cpp
  src/core/staging_dir.cpp
  src/io/tum_reader.cpp
  src/core/primitive.cpp
  src/core/scatter.cpp
  src/io/cloud_io.cpp
  src/preprocess/preprocess.cpp
  src/preprocess/organized_normals.cpp
  src/segment/organized.cpp
  src/segment/plane_joins.cpp
  src/segment/sensor_frame.cpp
  src/segment/labels.cpp
  src/segment/lccp.cpp
  src/segment/supervoxels.cpp
  src/segment/clustering.cpp
  src/segment/registry.cpp
  src/fit/ransac_fit.cpp
  src/fit/hypothesis_score.cpp
  src/fit/surface_distance.cpp
  src/fit/weighted_inliers.cpp
  src/fit/shift_refit.cpp
  src/fit/contacts.cpp
  src/fit/extraction.cpp
  src/graph/frustum.cpp
  src/graph/scene_graph.cpp
  src/fusion/aabb_grid.cpp
  src/fusion/primitive_memory.cpp
  src/fusion/fusion.cpp
  src/fusion/primitive_json.cpp
  src/fusion/bench_fusion.cpp
  src/eval/surface_match.cpp
  src/eval/point_grid.cpp
  src/eval/metrics.cpp
  src/eval/noise_bound.cpp
)
add_library(primscene::perception ALIAS primscene_perception)
set_target_properties(primscene_perception PROPERTIES EXPORT_NAME perception)
target_include_directories(primscene_perception PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(primscene_perception
  PUBLIC Eigen3::Eigen ${PCL_LIBRARIES} opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(primscene_perception PRIVATE ${PRIMSCENE_WARNINGS})
target_include_directories(primscene_perception SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(primscene_perception PUBLIC ${PCL_DEFINITIONS})
install(TARGETS primscene_perception EXPORT primsceneTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
