# The primscene command line: one executable with subcommands, one runner per experiment.
add_executable(primscene
  main.cpp
  render_command.cpp
  bench_render.cpp
  perception_loop.cpp
  primitive_mesh.cpp
  run_command.cpp
  extract_command.cpp
  fuse_command.cpp
  stages_command.cpp
  bench_perception.cpp
  bench_supervoxels.cpp
)
find_package(assimp REQUIRED)
target_compile_definitions(primscene PRIVATE
  PRIMSCENE_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_kitchen.py"
  PRIMSCENE_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/configs/kitchen58.yaml")
target_include_directories(primscene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(primscene PRIVATE primscene::sim primscene::perception CLI11::CLI11 assimp::assimp)
target_compile_options(primscene PRIVATE ${PRIMSCENE_WARNINGS})
install(TARGETS primscene RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
