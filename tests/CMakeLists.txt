# Tests. One executable per feature, one ctest entry per executable. Real recordings live in tests/data
# (GRASPFLOW_TEST_DATA), each folder with its README, provenance and licence: a bare clone tests itself.
set(GRASPFLOW_TEST_DATA "${PROJECT_SOURCE_DIR}/tests/data")

# graspflow_test(NAME SOURCES a.cpp... [LIBS lib...] [LABELS l...] [TIMEOUT s])
function(graspflow_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  foreach(src IN LISTS T_SOURCES)
    if(NOT IS_ABSOLUTE ${src} AND NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
      message(WARNING "test ${name} not built: ${CMAKE_CURRENT_SOURCE_DIR}/${src} is missing")
      return()
    endif()
  endforeach()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE GF_TEST_DATA="${GRASPFLOW_TEST_DATA}"
                                             GF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${T_LABELS}"
                                          ENVIRONMENT "GRASPFLOW_PLUGIN_PATH=")
endfunction()

# graspflow_bench(NAME SOURCES a.cpp... [LIBS lib...]): built into bin/, run by `make bench` only.
function(graspflow_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/bench)
  target_link_libraries(${name} PRIVATE ${B_LIBS})
  target_compile_definitions(${name} PRIVATE GF_TEST_DATA="${GRASPFLOW_TEST_DATA}" GF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

foreach(area core stages plugins io ros sim integration accuracy mission slurm fuzz bench install)
  # tests/bench holds only benchmarks: the sanitizer presets (GRASPFLOW_BUILD_BENCH OFF) skip it, as
  # sim/ and mission/ skip theirs.
  if(area STREQUAL "bench" AND NOT GRASPFLOW_BUILD_BENCH)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
