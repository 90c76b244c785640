# Plugins: thin adapters that wrap stages/ as graph nodes (ports, params, docs), one folder per plugin.
# libgraspflow_types.so (lib/) gives every port type one identity across plugins.
add_library(graspflow_types SHARED types/types.cpp)
add_library(graspflow::types ALIAS graspflow_types)
target_include_directories(graspflow_types PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/types/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(graspflow_types PUBLIC graspflow_core graspflow_stage_types)
set_target_properties(graspflow_types PROPERTIES EXPORT_NAME types)
install(TARGETS graspflow_types graspflow_stage_types EXPORT graspflowTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY types/include/graspflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

foreach(plugin vision geometry grasp io sim ros)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${plugin}/CMakeLists.txt)
    add_subdirectory(${plugin})
  endif()
endforeach()
