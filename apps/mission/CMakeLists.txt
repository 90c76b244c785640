# graspflow_mission: the closed-loop grasp mission and its evaluation. Minimum-snap trajectories, the
# drone model and the lawn-mower scan are plain code (Eigen only); the state machine and the evaluation
# fly the drone against the simulator (stages/sim) and run the graphs through the embedded runtime API.
add_library(graspflow_mission STATIC src/trajectory.cpp src/drone.cpp src/scan.cpp)
target_include_directories(graspflow_mission PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(graspflow_mission PUBLIC Eigen3::Eigen)
# The occupancy map (OctoMap) and the planner (OMPL) belong to the mission only: neither core/ nor stages/
# depends on them. OMPL's config sets variables, not targets: wrap them in one imported target.
find_package(octomap CONFIG REQUIRED)
find_package(ompl CONFIG REQUIRED)
if(NOT TARGET graspflow_ompl)
  add_library(graspflow_ompl INTERFACE IMPORTED)
  set_target_properties(graspflow_ompl PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}"
                                                  INTERFACE_LINK_LIBRARIES "${OMPL_LIBRARIES}")
endif()
target_sources(graspflow_mission PRIVATE src/occupancy_map.cpp src/planner.cpp)
target_link_libraries(graspflow_mission PUBLIC opencv_core PRIVATE octomap graspflow_ompl)
if(TARGET graspflow_stages_sim AND TARGET graspflow_stages_grasp)
  target_sources(graspflow_mission PRIVATE src/mission.cpp src/states_scan.cpp src/states_top.cpp src/states_side.cpp
    src/states_end.cpp src/perception.cpp src/report.cpp src/memory.cpp src/state_table.cpp src/flight.cpp src/eval.cpp src/campaign.cpp src/records.cpp)
  target_link_libraries(graspflow_mission PUBLIC graspflow_core graspflow_types graspflow_stages_sim
                                                 graspflow_stages_grasp PRIVATE opencv_imgproc opencv_imgcodecs)
  target_compile_definitions(graspflow_mission PRIVATE
    GF_MISSION_SOURCE_GRAPHS="${PROJECT_SOURCE_DIR}/graphs" GF_MISSION_SOURCE_SCRIPTS="${PROJECT_SOURCE_DIR}/scripts"
    GF_MISSION_INSTALL_GRAPHS="${CMAKE_INSTALL_FULL_DATADIR}/graspflow/graphs")
  # The graphs the mission runs need these plugins built.
  foreach(p graspflow_vision graspflow_geometry graspflow_grasp)
    if(TARGET ${p})
      add_dependencies(graspflow_mission ${p})
    endif()
  endforeach()
endif()
