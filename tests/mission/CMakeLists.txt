# The mission: trajectories, drone model, scan, state machine and the short evaluation runs.
foreach(t trajectory drone scan)
  graspflow_test(test_${t} SOURCES test_${t}.cpp LIBS graspflow_mission LABELS mission)
endforeach()
if(TARGET graspflow_stages_sim AND TARGET graspflow_stages_grasp)
  # The occupancy map and the planner against simulated depth frames (seconds).
  foreach(t map planner)
    graspflow_test(test_${t} SOURCES test_${t}.cpp LIBS graspflow_mission LABELS mission)
  endforeach()
  # The object memory (tracks) and the state table's termination argument (seconds).
  graspflow_test(test_memory SOURCES test_memory.cpp LIBS graspflow_mission LABELS mission)
  # Under ASan + UBSan (-O1) the suite's missions fly ~9x slower: 975 s measured on 2 cores, 702 s of it the
  # property test over generated worlds.
  set(mission_timeout 900)
  if(CMAKE_CXX_FLAGS MATCHES "sanitize")
    set(mission_timeout 2400)
  endif()
  graspflow_test(test_mission SOURCES test_mission.cpp LIBS graspflow_mission LABELS mission
                 TIMEOUT ${mission_timeout})
  target_compile_definitions(test_mission PRIVATE GF_CLI="$<TARGET_FILE:graspflow>")
  add_dependencies(test_mission graspflow)
  graspflow_test(test_eval SOURCES test_eval.cpp LIBS graspflow_mission LABELS mission TIMEOUT 1200)
  graspflow_test(test_eval_campaign SOURCES test_eval_campaign.cpp LIBS graspflow_mission LABELS mission TIMEOUT 600)
  # eval --shard, batch --shard and merge through the program (a minute or two).
  graspflow_test(test_shard SOURCES test_shard.cpp LIBS graspflow_stages_sim nlohmann_json::nlohmann_json LABELS mission
                 TIMEOUT 900)
  target_compile_definitions(test_shard PRIVATE GF_CLI="$<TARGET_FILE:graspflow>")
  add_dependencies(test_shard graspflow)
endif()
if(TARGET graspflow_stages_sim AND TARGET graspflow_stages_grasp AND GRASPFLOW_BUILD_BENCH)
  graspflow_bench(bench_eval SOURCES bench_eval.cpp LIBS graspflow_mission)
  graspflow_bench(bench_campaign SOURCES bench_campaign.cpp LIBS graspflow_mission)
  graspflow_bench(bench_map SOURCES bench_map.cpp LIBS graspflow_mission graspflow_stages_sim)
  graspflow_bench(bench_shard SOURCES bench_shard.cpp LIBS nlohmann_json::nlohmann_json)
  target_compile_definitions(bench_shard PRIVATE GF_CLI="$<TARGET_FILE:graspflow>")
  add_dependencies(bench_shard graspflow)
endif()
