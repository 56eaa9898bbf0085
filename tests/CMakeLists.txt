include(GoogleTest)

# primscene_add_test(NAME SOURCE LIBS <libs...> LABELS <labels...> [OPEN <gtest filter>])
# Data paths come in as compile definitions, never the working directory.
# OPEN names test cases that state a target of an open issue which the code does not meet yet:
# they are registered with the label `open` (and the prefix "open:"), which the default test run
# (scripts/test.sh) leaves out and `scripts/test.sh -L open` runs. Every other case keeps LABELS.
function(primscene_add_test name source)
  cmake_parse_arguments(ARG "" "OPEN" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${PRIMSCENE_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    PRIMSCENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PRIMSCENE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    PRIMSCENE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PRIMSCENE_BINARY="$<TARGET_FILE_DIR:${name}>/primscene")
  if(ARG_OPEN)
    gtest_discover_tests(${name} TEST_FILTER "-${ARG_OPEN}" PROPERTIES LABELS "${ARG_LABELS}"
      ENVIRONMENT "EGL_PLATFORM=surfaceless" DISCOVERY_TIMEOUT 60)
    gtest_discover_tests(${name} TEST_FILTER "${ARG_OPEN}" TEST_PREFIX "open:" PROPERTIES LABELS "open"
      ENVIRONMENT "EGL_PLATFORM=surfaceless" DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}"
      ENVIRONMENT "EGL_PLATFORM=surfaceless" DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

primscene_add_test(config_test perception/core/config_test.cpp LIBS primscene::perception LABELS unit)
if(PRIMSCENE_BUILD_SIM)
  primscene_add_test(sensor_model_test sim/sensor_model_test.cpp LIBS primscene_sim_sensor LABELS unit)
endif()
if(PRIMSCENE_BUILD_SIM)
  find_package(mujoco REQUIRED)
  primscene_add_test(renderer_test sim/renderer_test.cpp LIBS primscene::sim mujoco::mujoco LABELS render)
endif()
if(PRIMSCENE_BUILD_SIM)
  primscene_add_test(scene_test sim/scene_test.cpp LIBS primscene::sim mujoco::mujoco LABELS unit)
  primscene_add_test(cli_test sim/cli_test.cpp LIBS primscene::sim LABELS render)
  add_dependencies(cli_test primscene)
endif()
# --- perception front end (issue 3) -----------------------------------------------------------
primscene_add_test(primitive_test perception/core/primitive_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(scatter_test perception/core/scatter_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(pixel_rows_test perception/core/pixel_rows_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(ransac_fit_test perception/fit/ransac_fit_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(hypothesis_score_test perception/fit/hypothesis_score_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(shift_refit_test perception/fit/shift_refit_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(surface_distance_test perception/fit/surface_distance_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(weighted_inliers_test perception/fit/weighted_inliers_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(contacts_test perception/fit/contacts_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(extraction_test perception/fit/extraction_test.cpp LIBS primscene::perception LABELS unit)
# Open (issue 3): on the analytic tabletop LCCP gives each object its segments (coverage 0.96 / 0.96 / 0.95 with
# the sanity criterion; 0.00 for both boxes without it), but small segments along the objects' contact with the
# floor mix floor and object (2026-12-24: four, purity 0.55 / 0.62 / 0.72 / 0.80; two at 0.65 / 0.67 before
# preprocess.normals' edge distances went from 2 to 0.5 px; the test asks 0.8). With segment.lccp's
# clustering_normals fine (thirty-fifth session): two, 0.72 / 0.57, coverage 0.99 / 0.98 / 1.00.
primscene_add_test(segmentation_test perception/segment/segmentation_test.cpp LIBS primscene::perception LABELS unit
  OPEN "All/Backends.TabletopObjectsInOwnSegmentsWithRightTypes/lccp")
primscene_add_test(plane_joins_test perception/segment/plane_joins_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(sensor_frame_test perception/segment/sensor_frame_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(supervoxels_test perception/segment/supervoxels_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(registry_test perception/segment/registry_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(preprocess_test perception/preprocess/preprocess_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(organized_normals_test perception/preprocess/organized_normals_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(cloud_io_test perception/io/cloud_io_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(tum_reader_test perception/io/tum_reader_test.cpp LIBS primscene::perception LABELS unit)
if(PRIMSCENE_BUILD_SIM)
  # Renders its frames with the primscene binary at test time (about 2 s on llvmpipe).
  # Open (issue 3): 95 % matched surfaces on rendered kitchen and tabletop frames together; measured
  # 84.2 % on 2026-12-24 (kitchen 77.9 %, tabletop 94.7 %; 83.6 % with PCL's normal edge distances,
  # kitchen 74.7 %, tabletop 98.2 %; 78.3 % on 2026-12-17, 70.4 % before).
  # The tabletop alone meets it (DefaultBackendMatchesTabletopSurfaces, not open).
  primscene_add_test(rendered_frames_test perception/fit/rendered_frames_test.cpp LIBS primscene::perception LABELS render
    OPEN "RenderedFrames.DefaultBackendMatchesSurfaces")
  add_dependencies(rendered_frames_test primscene)
endif()
# --- scene graph, fusion, metrics (issue: graph/fusion/eval) ----------------------------------
primscene_add_test(scene_graph_test perception/graph/scene_graph_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(fusion_test perception/fusion/fusion_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(fusion_index_test perception/fusion/fusion_index_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(metrics_test perception/eval/metrics_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(surface_match_test perception/eval/surface_match_test.cpp LIBS primscene::perception LABELS unit)
primscene_add_test(noise_bound_test perception/eval/noise_bound_test.cpp LIBS primscene::perception LABELS unit)
# --- metric regression against results/reference/ --------------------------------------------
if(PRIMSCENE_BUILD_SIM)
  primscene_add_test(kitchen_regression_test regression/kitchen_regression_test.cpp LIBS primscene::sim LABELS regression)
  add_dependencies(kitchen_regression_test primscene)
endif()
# --- scripts ------------------------------------------------------------------------------------
if(PRIMSCENE_BUILD_SIM)
  # scripts/bench_seeds.sh (matched surfaces over seeds, paired A / B) on one rendered view, about 6 s.
  add_test(NAME bench_seeds_script
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/scripts/bench_seeds_test.sh $<TARGET_FILE:primscene>)
  set_tests_properties(bench_seeds_script PROPERTIES LABELS render ENVIRONMENT "EGL_PLATFORM=surfaceless")
endif()

# The .glb export (experiments/primitive_mesh.cpp, part of the primscene binary), read back with assimp.
if(PRIMSCENE_BUILD_SIM)
  find_package(assimp REQUIRED)
  primscene_add_test(primitive_mesh_test experiments/primitive_mesh_test.cpp
    LIBS primscene::perception assimp::assimp LABELS unit)
  target_sources(primitive_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/experiments/primitive_mesh.cpp)
  target_include_directories(primitive_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/experiments)
endif()
