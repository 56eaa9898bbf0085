# primscene_sim: MuJoCo scenes, head kinematics, EGL rendering, sensor noise, ground truth, export.
find_package(mujoco REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)

# The sensor model has no MuJoCo or GL dependency: a library of its own keeps its tests light.
add_library(primscene_sim_sensor src/sensor_model.cpp)
target_include_directories(primscene_sim_sensor PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(primscene_sim_sensor PUBLIC primscene::perception)
target_compile_options(primscene_sim_sensor PRIVATE ${PRIMSCENE_WARNINGS})

add_library(primscene_sim
  src/egl_context.cpp
  src/renderer.cpp
  src/scene.cpp
  src/surfaces.cpp
  src/ground_truth_cloud.cpp
  src/simulator.cpp
  src/trajectory.cpp
  src/tum_writer.cpp
)
add_library(primscene::sim ALIAS primscene_sim)
set_target_properties(primscene_sim PROPERTIES EXPORT_NAME sim)
set_target_properties(primscene_sim_sensor PROPERTIES EXPORT_NAME sim_sensor)
target_include_directories(primscene_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(primscene_sim
  PUBLIC primscene::perception primscene_sim_sensor
  PRIVATE mujoco::mujoco OpenGL::EGL OpenGL::OpenGL)
target_compile_options(primscene_sim PRIVATE ${PRIMSCENE_WARNINGS})

install(TARGETS primscene_sim primscene_sim_sensor EXPORT primsceneTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
