# Unit tests of the algorithms in stages/ (no runtime, no plugins): one executable per feature.
graspflow_test(test_pose_estimator SOURCES test_pose_estimator.cpp LIBS graspflow_stages_grasp)
