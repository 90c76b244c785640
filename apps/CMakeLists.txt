# The `graspflow` command line program. Each subcommand is one file, graspflow/cmd_*.cpp, that registers
# itself (cli.hpp). The mission and evaluation library lives in apps/mission.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mission/CMakeLists.txt)
  add_subdirectory(mission)
endif()
file(GLOB GRASPFLOW_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/graspflow/cmd_*.cpp)
if(NOT TARGET graspflow_ros_bridge)  # `convert` and `ros` need ROS 1 (plugins/ros)
  list(FILTER GRASPFLOW_COMMANDS EXCLUDE REGEX "cmd_(convert|ros)\\.cpp$")
endif()
add_executable(graspflow graspflow/main.cpp graspflow/cli.cpp graspflow/output_paths.cpp graspflow/stream_binding.cpp
  graspflow/shard.cpp graspflow/eval_files.cpp graspflow/batch.cpp graspflow/graph_run.cpp ${GRASPFLOW_COMMANDS})
target_include_directories(graspflow PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(graspflow PRIVATE graspflow_core graspflow_types CLI11::CLI11)
# Libraries that some subcommands need (the simulator for `sim`, the mission for `mission` and `eval`).
foreach(lib graspflow_stages_sim graspflow_stages_io graspflow_mission graspflow_ros_bridge)
  if(TARGET ${lib})
    target_link_libraries(graspflow PRIVATE ${lib})
  endif()
endforeach()
if(TARGET graspflow_ros_bridge)
  target_compile_definitions(graspflow PRIVATE GRASPFLOW_WITH_ROS)
endif()
install(TARGETS graspflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
