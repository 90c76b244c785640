# graspflow_add_plugin(NAME SOURCES src... [LIBRARIES lib...])
#
# Builds libgraspflow_<NAME>.so, a stage plugin the runtime loads by its short name NAME. Works in the
# graspflow tree and, through find_package(graspflow CONFIG), in out-of-tree projects.
function(graspflow_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  set(target graspflow_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET graspflow::core)
    target_link_libraries(${target} PRIVATE graspflow::core ${ARG_LIBRARIES})
  else()
    target_link_libraries(${target} PRIVATE graspflow_core ${ARG_LIBRARIES})
  endif()
  # Keep libgraspflow_types.so as a dependency even though a plugin references none of its symbols directly
  # (port types are identified by name and typeinfo): loading it registers the port type names.
  target_link_options(${target} PRIVATE "LINKER:--no-as-needed")
  set_target_properties(${target} PROPERTIES PREFIX "lib" OUTPUT_NAME graspflow_${name}
                                             CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED GRASPFLOW_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GRASPFLOW_PLUGIN_OUTPUT_DIR})
  endif()
  if(DEFINED GRASPFLOW_PLUGIN_INSTALL_DIR AND PROJECT_NAME STREQUAL "graspflow")
    install(TARGETS ${target} LIBRARY DESTINATION ${GRASPFLOW_PLUGIN_INSTALL_DIR})
  endif()
endfunction()
