# Plugin `ros`: ROS 1 bags in (rosbag_source) and live topics in (ros_source, for `graspflow ros`).
#
# Every translation unit that includes a ROS header is in graspflow_ros_bridge, compiled as C++17: the
# generated message serializers use std::allocator::rebind, which libstdc++ 12 dropped in C++20. The
# bridge's public headers (bridge/include/graspflow/ros/*.hpp) hold no ROS type, so the plugin's adapters
# and the CLI stay C++20.
if(NOT GRASPFLOW_WITH_ROS)
  return()
endif()

# Shared, so that the program and the plugin share one node, one stop flag (node.hpp).
add_library(graspflow_ros_bridge SHARED bridge/src/bag.cpp bridge/src/convert.cpp bridge/src/node.cpp)
target_include_directories(graspflow_ros_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bridge/include)
target_link_libraries(graspflow_ros_bridge PUBLIC graspflow_stage_types graspflow_stages_io opencv_core
                                           PRIVATE PkgConfig::GF_ROS opencv_imgproc)
set_target_properties(graspflow_ros_bridge PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
install(TARGETS graspflow_ros_bridge LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

graspflow_add_plugin(ros SOURCES plugin.cpp rosbag_source.cpp ros_source.cpp
  LIBRARIES graspflow_types graspflow_ros_bridge)
