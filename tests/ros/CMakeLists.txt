# ROS 1 (plugins/ros): bags in (test_rosbag) and the node on a real master (test_ros_node). Built only with
# GRASPFLOW_WITH_ROS.
if(NOT GRASPFLOW_WITH_ROS)
  return()
endif()
graspflow_test(test_rosbag SOURCES test_rosbag.cpp LIBS nlohmann_json::nlohmann_json opencv_imgcodecs
               LABELS ros TIMEOUT 300)
add_dependencies(test_rosbag graspflow graspflow_io graspflow_ros graspflow_vision graspflow_geometry
                 graspflow_grasp)

# A real master, rosbag play and the node in a private network namespace (needs root or user namespaces;
# exit 77 = skipped only when a daemon cannot start here).
add_test(NAME test_ros_node COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ros_node.sh ${PROJECT_BINARY_DIR}
                                    ${PROJECT_SOURCE_DIR})
set_tests_properties(test_ros_node PROPERTIES TIMEOUT 180 LABELS ros SKIP_RETURN_CODE 77
                                              ENVIRONMENT "GRASPFLOW_PLUGIN_PATH=")
