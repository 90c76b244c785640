cmake_minimum_required(VERSION 3.25)
# C is enabled too: on Debian 12, find_package(PCL) fails at generate time (VTK::mpi needs MPI::MPI_C) without it.
project(graspflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(GRASPFLOW_BUILD_TESTS "Build the test suite" ON)
option(GRASPFLOW_BUILD_BENCH "Build the benchmarks (make bench)" ON)
option(GRASPFLOW_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(GRASPFLOW_WERROR "Treat warnings as errors" OFF)

include(GNUInstallDirs)
set(GRASPFLOW_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/graspflow/plugins")

add_compile_options(-Wall -Wextra)
if(GRASPFLOW_WERROR)
  add_compile_options(-Werror)
endif()

# Build tree layout: bin/, lib/ (core and shared types), plugins/ (one .so per plugin). The plugin loader
# finds build/plugins from the location of libgraspflow_core.so.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(GRASPFLOW_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../..")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

find_package(Threads REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d)
find_package(CLI11 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io kdtree search features sample_consensus segmentation filters)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GraspflowPlugin)

# ROS 1 (plugins/ros, `graspflow convert`, `graspflow ros`): on by default when Debian's ROS packages are there.
include(GraspflowRos)
option(GRASPFLOW_WITH_ROS "Build the ROS 1 plugin (rosbag_source, ros_source) and `graspflow ros`/`convert`"
       ${GRASPFLOW_ROS_FOUND})
if(GRASPFLOW_WITH_ROS AND NOT GRASPFLOW_ROS_FOUND)
  message(FATAL_ERROR "GRASPFLOW_WITH_ROS is ON but roscpp/rosbag_storage/... were not found by pkg-config "
                      "(install them with `make deps`)")
endif()
if(GRASPFLOW_WITH_ROS)
  message(STATUS "graspflow: ROS 1 support ON (roscpp ${GF_ROS_roscpp_VERSION}, rosbag_storage "
                 "${GF_ROS_rosbag_storage_VERSION})")
else()
  message(STATUS "graspflow: ROS 1 support OFF (roscpp, rosbag_storage and the message packages not found; "
                 "`make deps` installs them)")
endif()

add_subdirectory(core)
add_subdirectory(stages)
add_subdirectory(plugins)
add_subdirectory(apps)

if(GRASPFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Installed package: find_package(graspflow CONFIG) gives graspflow::core and graspflow_add_plugin().
include(CMakePackageConfigHelpers)
install(EXPORT graspflowTargets NAMESPACE graspflow:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspflow)
configure_package_config_file(cmake/graspflowConfig.cmake.in ${PROJECT_BINARY_DIR}/graspflowConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspflow)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/graspflowConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/graspflowConfig.cmake ${PROJECT_BINARY_DIR}/graspflowConfigVersion.cmake
              cmake/GraspflowPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/graspflow)
install(DIRECTORY graphs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/graspflow/graphs)
