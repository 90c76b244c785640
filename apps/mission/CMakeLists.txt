# graspflow_mission: the closed-loop grasp mission and its evaluation. Minimum-snap trajectories, the
# drone model and the lawn-mower scan are plain code (Eigen only); the state machine and the evaluation
# fly the drone against the simulator (stages/sim) and run the graphs through the embedded runtime API.
add_library(graspflow_mission STATIC src/trajectory.cpp src/drone.cpp src/scan.cpp)
target_include_directories(graspflow_mission PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_mission PUBLIC Eigen3::Eigen)
