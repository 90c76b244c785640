# Accuracy against the simulator's exact ground truth, through the shipped graphs. Each test prints its
# measured mean / max and writes them to <build>/accuracy/<name>.json for the README.
if(NOT TARGET graspflow_test_scenes OR NOT TARGET graspflow_stages_geometry OR NOT TARGET graspflow_stages_vision)
  message(WARNING "tests/accuracy needs stages/sim, stages/vision and stages/geometry: skipped")
  return()
endif()
set(GF_ACCURACY_LIBS graspflow_test_scenes graspflow_stages_vision graspflow_stages_geometry graspflow_stages_grasp
                     opencv_imgproc)
set(GF_ACCURACY_TESTS test_top_grasp_accuracy test_side_grasp_accuracy test_detect_accuracy)
foreach(t ${GF_ACCURACY_TESTS})
  graspflow_test(${t} SOURCES ${t}.cpp LIBS ${GF_ACCURACY_LIBS} LABELS accuracy)
  add_dependencies(${t} graspflow_vision graspflow_geometry graspflow_grasp)
endforeach()
