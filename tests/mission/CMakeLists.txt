# The mission: trajectories, drone model, scan, state machine and the short evaluation runs.
foreach(t trajectory drone scan)
  graspflow_test(test_${t} SOURCES test_${t}.cpp LIBS graspflow_mission LABELS mission)
endforeach()
