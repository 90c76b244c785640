# ROS 1 (plugins/ros): bags in (test_rosbag) and the node on a real master (test_ros_node). Built only with
# GRASPFLOW_WITH_ROS.
if(NOT GRASPFLOW_WITH_ROS)
  return()
endif()
graspflow_test(test_rosbag SOURCES test_rosbag.cpp LIBS nlohmann_json::nlohmann_json opencv_imgcodecs
               LABELS ros TIMEOUT 300)
add_dependencies(test_rosbag graspflow graspflow_io graspflow_ros graspflow_vision graspflow_geometry
                 graspflow_grasp)
