# The algorithms: plain functions and small classes on plain data (cv::Mat, Eigen, types.hpp).
# Nothing here includes a graspflow runtime header; tests/stages calls these directly.
add_library(graspflow_stage_types INTERFACE)
target_include_directories(graspflow_stage_types INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(graspflow_stage_types INTERFACE opencv_core Eigen3::Eigen)
install(DIRECTORY include/graspflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Each area adds its sources to its own static library (PIC, linked into plugins and apps).
foreach(area vision geometry grasp io sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
