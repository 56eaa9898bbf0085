include(GoogleTest)

# primscene_add_test(NAME SOURCE LIBS <libs...> LABELS <labels...>)
# Data paths come in as compile definitions, never the working directory.
function(primscene_add_test name source)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${PRIMSCENE_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    PRIMSCENE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PRIMSCENE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    PRIMSCENE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PRIMSCENE_BINARY="$<TARGET_FILE_DIR:${name}>/primscene")
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}"
    ENVIRONMENT "EGL_PLATFORM=surfaceless" DISCOVERY_TIMEOUT 60)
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
