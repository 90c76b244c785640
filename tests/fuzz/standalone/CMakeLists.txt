# A tiny clang-only project that builds the libFuzzer targets from the parser sources alone, so the fuzz
# smoke of `make test` does not rebuild graspflow with clang. Configured by ../run_fuzz_smoke.sh.
cmake_minimum_required(VERSION 3.25)
project(graspflow_fuzz_smoke C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT GF_SOURCE_DIR)
  message(FATAL_ERROR "pass -DGF_SOURCE_DIR=<graspflow source root>")
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
set(flags -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)

add_executable(fuzz_tum_index ${GF_SOURCE_DIR}/tests/fuzz/fuzz_tum_index.cpp ${GF_SOURCE_DIR}/stages/io/src/tum_index.cpp
                              ${GF_SOURCE_DIR}/stages/io/src/associate.cpp)
target_include_directories(fuzz_tum_index PRIVATE ${GF_SOURCE_DIR}/stages/io/include)
target_link_libraries(fuzz_tum_index PRIVATE Eigen3::Eigen)
set(targets fuzz_tum_index)

if(EXISTS ${GF_SOURCE_DIR}/stages/sim/src/world.cpp)
  find_package(OpenCV 4 REQUIRED COMPONENTS core)  # types.hpp includes opencv2/core.hpp
  add_executable(fuzz_world ${GF_SOURCE_DIR}/tests/fuzz/fuzz_world.cpp ${GF_SOURCE_DIR}/stages/sim/src/world.cpp)
  target_include_directories(fuzz_world PRIVATE ${GF_SOURCE_DIR}/stages/sim/include ${GF_SOURCE_DIR}/stages/include)
  target_link_libraries(fuzz_world PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core)
  list(APPEND targets fuzz_world)
endif()

# The readers of stages/io (PCD, camera.json, PNG images), instrumented once for three fuzzers.
set(lib_flags -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL 1.12 REQUIRED COMPONENTS common io)
set(io ${GF_SOURCE_DIR}/stages/io/src)
add_library(gf_fuzz_io STATIC ${io}/associate.cpp ${io}/image_io.cpp ${io}/pcd_reader.cpp ${io}/tum_index.cpp
                              ${io}/tum_writer.cpp)
target_include_directories(gf_fuzz_io PUBLIC ${GF_SOURCE_DIR}/stages/io/include ${GF_SOURCE_DIR}/stages/include)
target_link_libraries(gf_fuzz_io PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core opencv_imgproc
                                        opencv_imgcodecs ${PCL_LIBRARIES})
target_include_directories(gf_fuzz_io SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(gf_fuzz_io PUBLIC ${PCL_DEFINITIONS})
target_compile_options(gf_fuzz_io PRIVATE ${lib_flags})
foreach(t fuzz_pcd fuzz_camera fuzz_image)
  add_executable(${t} ${GF_SOURCE_DIR}/tests/fuzz/${t}.cpp)
  target_link_libraries(${t} PRIVATE gf_fuzz_io)
  list(APPEND targets ${t})
endforeach()

# The runtime (core), instrumented, as a shared library with the soname of the real one: the plugins of the
# suite's build, loaded by fuzz_graph, bind to it instead of the uninstrumented copy.
find_package(TBB REQUIRED)
file(GLOB core_sources ${GF_SOURCE_DIR}/core/src/*.cpp)
add_library(gf_fuzz_core SHARED ${core_sources})
target_include_directories(gf_fuzz_core PUBLIC ${GF_SOURCE_DIR}/core/include)
target_link_libraries(gf_fuzz_core PUBLIC nlohmann_json::nlohmann_json PRIVATE TBB::tbb ${CMAKE_DL_LIBS})
target_compile_definitions(gf_fuzz_core PRIVATE GF_INSTALL_PLUGIN_DIR="/nonexistent/graspflow/plugins")
target_compile_options(gf_fuzz_core PRIVATE ${lib_flags})
target_link_options(gf_fuzz_core PRIVATE -fsanitize=address,undefined)
set_target_properties(gf_fuzz_core PROPERTIES OUTPUT_NAME graspflow_core VERSION 0.1.0 SOVERSION 0)
foreach(t fuzz_graph fuzz_subgraph)
  add_executable(${t} ${GF_SOURCE_DIR}/tests/fuzz/${t}.cpp)
  target_link_libraries(${t} PRIVATE gf_fuzz_core)
  list(APPEND targets ${t})
endforeach()

foreach(t ${targets})
  target_compile_options(${t} PRIVATE ${flags})
  target_link_options(${t} PRIVATE ${flags})
endforeach()
