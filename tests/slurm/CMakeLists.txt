# The Slurm path (scripts/slurm/) on a one-node cluster that the test starts and stops itself: a 4-task
# array of a 40-world campaign and its merge job against the unsharded run (cmp). Exit 77 (the daemons
# cannot start here, with the reason) is reported by ctest as skipped, never as passed.
# Not under the sanitizer presets: two 40-world campaigns there take far longer than the bound, and the
# shard and merge code they would check runs under them in test_shard.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize" OR NOT TARGET graspflow)
  return()
endif()
add_test(NAME test_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:graspflow> ${PROJECT_SOURCE_DIR} 40
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(test_slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200 LABELS "slurm;mission"
                                           ENVIRONMENT "GRASPFLOW_PLUGIN_PATH=")
