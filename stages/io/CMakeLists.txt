# Recorded streams: TUM RGB-D folders (read and write), organized PCD clouds, and RGB/depth stamp association.
add_library(graspflow_stages_io STATIC
  src/associate.cpp
  src/image_io.cpp
  src/overlay.cpp
  src/pcd_reader.cpp
  src/tum_index.cpp
  src/tum_reader.cpp
  src/tum_writer.cpp)
target_include_directories(graspflow_stages_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(graspflow_stages_io PUBLIC graspflow_stage_types nlohmann_json::nlohmann_json
                                          PRIVATE opencv_imgcodecs opencv_imgproc ${PCL_LIBRARIES})
