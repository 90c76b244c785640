# Plugins for the runtime's tests; built into build/tests/plugins, never installed.
set(GF_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins)
foreach(p testing noentry badabi dupe unresolved)
  add_library(graspflow_test_${p} MODULE ${p}.cpp)
  target_link_libraries(graspflow_test_${p} PRIVATE graspflow_core)
  set_target_properties(graspflow_test_${p} PROPERTIES PREFIX "lib" OUTPUT_NAME graspflow_${p}
                        LIBRARY_OUTPUT_DIRECTORY ${GF_TEST_PLUGIN_DIR} CXX_VISIBILITY_PRESET hidden)
endforeach()
