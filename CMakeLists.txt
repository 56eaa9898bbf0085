cmake_minimum_required(VERSION 3.18)
project(primscene VERSION 0.1.0 LANGUAGES C CXX)

option(PRIMSCENE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PRIMSCENE_BUILD_SIM "Build the MuJoCo/EGL simulator (perception alone builds without it)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# --- third-party packages (Debian bookworm) -----------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io search kdtree features filters segmentation sample_consensus)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for our own targets only.
set(PRIMSCENE_WARNINGS -Wall -Wextra -Wno-unused-parameter)

add_subdirectory(perception)
if(PRIMSCENE_BUILD_SIM)
  add_subdirectory(sim)
  add_subdirectory(experiments)
endif()

if(PRIMSCENE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# --- install + exported package -------------------------------------------------------------------
install(EXPORT primsceneTargets NAMESPACE primscene:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/primscene)
configure_package_config_file(cmake/primsceneConfig.cmake.in
  ${CMAKE_BINARY_DIR}/primsceneConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/primscene)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/primsceneConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/primsceneConfig.cmake ${CMAKE_BINARY_DIR}/primsceneConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/primscene)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/primscene/models)
