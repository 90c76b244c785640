# A tiny clang-only project that builds the libFuzzer targets from the parser sources alone, so the fuzz
# smoke of `make test` does not rebuild graspflow with clang. Configured by ../run_fuzz_smoke.sh.
cmake_minimum_required(VERSION 3.25)
project(graspflow_fuzz_smoke CXX)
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

foreach(t ${targets})
  target_compile_options(${t} PRIVATE ${flags})
  target_link_options(${t} PRIVATE ${flags})
endforeach()
