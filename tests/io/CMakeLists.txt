# Recorded streams in and out: TUM index/folder reading, PCD reading, association, and the io plugin's
# stages run through graphs (sync, sources, sinks, the bad-input corpus).
graspflow_test(test_tum_index SOURCES test_tum_index.cpp LIBS graspflow_stages_io LABELS io)
graspflow_test(test_associate SOURCES test_associate.cpp LIBS graspflow_stages_io LABELS io)
graspflow_test(test_tum_reader SOURCES test_tum_reader.cpp LIBS graspflow_stages_io opencv_imgcodecs LABELS io)
graspflow_test(test_pcd_reader SOURCES test_pcd_reader.cpp LIBS graspflow_stages_io ${PCL_LIBRARIES} LABELS io)
graspflow_test(test_io_plugin SOURCES test_io_plugin.cpp LIBS graspflow_core graspflow_types graspflow_stages_io opencv_imgcodecs LABELS io)
add_dependencies(test_io_plugin graspflow_io graspflow)  # the CLI test runs bin/graspflow
