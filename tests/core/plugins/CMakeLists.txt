# Plugins for the runtime's tests; never installed. `testing` goes to build/tests/plugins; the plugins
# that fail on purpose go to build/tests/plugins/broken, so that only the loader tests meet them.
set(GF_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins)
foreach(p testing noentry badabi dupe unresolved)
  add_library(graspflow_test_${p} MODULE ${p}.cpp)
  target_link_libraries(graspflow_test_${p} PRIVATE graspflow_core)
  set(dir ${GF_TEST_PLUGIN_DIR}/broken)
  if(p STREQUAL "testing")
    set(dir ${GF_TEST_PLUGIN_DIR})
  endif()
  set_target_properties(graspflow_test_${p} PROPERTIES PREFIX "lib" OUTPUT_NAME graspflow_${p}
                        LIBRARY_OUTPUT_DIRECTORY ${dir} CXX_VISIBILITY_PRESET hidden)
endforeach()
