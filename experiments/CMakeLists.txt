# The primscene command line: one executable with subcommands, one runner per experiment.
add_executable(primscene
  main.cpp
  render_command.cpp
  bench_render.cpp
)
target_include_directories(primscene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(primscene PRIVATE primscene::sim primscene::perception CLI11::CLI11)
target_compile_options(primscene PRIVATE ${PRIMSCENE_WARNINGS})
install(TARGETS primscene RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
