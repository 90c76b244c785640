# Fuzzing the parsers of files users hand us: the TUM index parser (with the online associator on its stamps)
# and the simulator's world loader. Three ways to run the same targets (fuzz_*.cpp):
#  1. corpus replay, any compiler, in the normal suite (fuzz_replay_*): seeds, shared real data, example worlds;
#  2. real libFuzzer binaries with -DGRASPFLOW_FUZZ=ON (clang): build/bin/fuzz_tum_index, fuzz_world;
#  3. fuzz_smoke in `make test`: builds a tiny standalone clang project (the parser sources, core for
#     fuzz_graph) and runs each fuzzer for 60 s; skipped (ctest SKIP) when clang++ or libFuzzer is missing.
# Targets: tum_index, world, camera (camera.json), pcd (header + body), image (PNG colour and depth loaders),
# graph (loader + validator + compiler with the real plugins), subgraph (trees of graph files, the same).
set(GF_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(fuzz_replay_tum_index fuzz_tum_index.cpp replay_main.cpp)
target_link_libraries(fuzz_replay_tum_index PRIVATE graspflow_stages_io)
set_target_properties(fuzz_replay_tum_index PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
add_test(NAME fuzz_replay_tum_index
         COMMAND fuzz_replay_tum_index ${GF_FUZZ_DIR}/corpus/tum_index ${GRASPFLOW_TEST_DATA}/tum_depth_txt_sample
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(fuzz_replay_tum_index PROPERTIES LABELS fuzz TIMEOUT 120)

if(TARGET graspflow_stages_sim)
  add_executable(fuzz_replay_world fuzz_world.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_world PRIVATE graspflow_stages_sim)
  set_target_properties(fuzz_replay_world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz_replay_world COMMAND fuzz_replay_world ${GF_FUZZ_DIR}/corpus/world ${PROJECT_SOURCE_DIR}/examples/worlds
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(fuzz_replay_world PROPERTIES LABELS fuzz TIMEOUT 120)
endif()

if(GRASPFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRASPFLOW_FUZZ=ON needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  set(GF_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  add_executable(fuzz_tum_index fuzz_tum_index.cpp ${PROJECT_SOURCE_DIR}/stages/io/src/tum_index.cpp
                                ${PROJECT_SOURCE_DIR}/stages/io/src/associate.cpp)
  target_include_directories(fuzz_tum_index PRIVATE ${PROJECT_SOURCE_DIR}/stages/io/include)
  target_link_libraries(fuzz_tum_index PRIVATE Eigen3::Eigen)
  if(TARGET graspflow_stages_sim)
    add_executable(fuzz_world fuzz_world.cpp ${PROJECT_SOURCE_DIR}/stages/sim/src/world.cpp)
    target_include_directories(fuzz_world PRIVATE ${PROJECT_SOURCE_DIR}/stages/sim/include)
    target_link_libraries(fuzz_world PRIVATE graspflow_stage_types nlohmann_json::nlohmann_json)
  endif()
  foreach(t fuzz_tum_index fuzz_world)
    if(TARGET ${t})
      target_compile_options(${t} PRIVATE ${GF_FUZZ_FLAGS})
      target_link_options(${t} PRIVATE ${GF_FUZZ_FLAGS})
    endif()
  endforeach()
endif()

# The readers of stages/io (camera.json, PCD, PNG) and the graph loader + validator: replayed over their
# corpora (seeds and every regression input) in the normal suite too.
foreach(t camera pcd image)
  add_executable(fuzz_replay_${t} fuzz_${t}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${t} PRIVATE graspflow_stages_io)
  set_target_properties(fuzz_replay_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME fuzz_replay_${t} COMMAND fuzz_replay_${t} ${GF_FUZZ_DIR}/corpus/${t} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(fuzz_replay_${t} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()
set(GF_FUZZ_PLUGINS graspflow_types graspflow_vision graspflow_geometry graspflow_grasp graspflow_io graspflow_sim)
add_executable(fuzz_replay_graph fuzz_graph.cpp replay_main.cpp)
target_link_libraries(fuzz_replay_graph PRIVATE graspflow_core)
set_target_properties(fuzz_replay_graph PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
add_dependencies(fuzz_replay_graph ${GF_FUZZ_PLUGINS})
add_test(NAME fuzz_replay_graph
         COMMAND fuzz_replay_graph ${GF_FUZZ_DIR}/corpus/graph ${PROJECT_SOURCE_DIR}/graphs
                 ${PROJECT_SOURCE_DIR}/examples/graphs ${PROJECT_SOURCE_DIR}/tests/core/graphs_bad
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(fuzz_replay_graph PROPERTIES LABELS fuzz TIMEOUT 300
                     ENVIRONMENT "GF_FUZZ_PLUGIN_DIR=${PROJECT_BINARY_DIR}/plugins;GRASPFLOW_PLUGIN_PATH=")
add_executable(fuzz_replay_subgraph fuzz_subgraph.cpp replay_main.cpp)
target_link_libraries(fuzz_replay_subgraph PRIVATE graspflow_core)
set_target_properties(fuzz_replay_subgraph PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
add_dependencies(fuzz_replay_subgraph ${GF_FUZZ_PLUGINS})
add_test(NAME fuzz_replay_subgraph COMMAND fuzz_replay_subgraph ${GF_FUZZ_DIR}/corpus/subgraph ${PROJECT_SOURCE_DIR}/graphs
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(fuzz_replay_subgraph PROPERTIES LABELS fuzz TIMEOUT 300
                     ENVIRONMENT "GF_FUZZ_PLUGIN_DIR=${PROJECT_BINARY_DIR}/plugins;GRASPFLOW_PLUGIN_PATH=")

# libFuzzer, GRASPFLOW_FUZZ_SECONDS per target (60 in `make test`; `make fuzz SECONDS=N` runs the same script
# longer). fuzz_graph loads this build's plugins.
set(GRASPFLOW_FUZZ_SECONDS 60 CACHE STRING "seconds per libFuzzer target in the fuzz_smoke test")
add_test(NAME fuzz_smoke
         COMMAND bash ${GF_FUZZ_DIR}/run_fuzz_smoke.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/smoke
                 ${GRASPFLOW_TEST_DATA} ${GRASPFLOW_FUZZ_SECONDS} ${PROJECT_BINARY_DIR}/plugins)
set_tests_properties(fuzz_smoke PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800 LABELS fuzz)
