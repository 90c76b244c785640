# Benchmarks, one folder per area (built into bench/, run by `make bench`).
foreach(d vision geometry sim graph core)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
