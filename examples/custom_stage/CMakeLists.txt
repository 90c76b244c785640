# An out-of-tree graspflow plugin: one new stage, built against an installed graspflow.
#
#   cmake -S examples/custom_stage -B build-custom -DCMAKE_PREFIX_PATH=/opt/graspflow
#   cmake --build build-custom
#   graspflow run examples/custom_stage/median_depth.json --plugin-path build-custom --stream REC/
cmake_minimum_required(VERSION 3.25)
project(graspflow_custom_stage LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(graspflow 0.1 CONFIG REQUIRED)  # graspflow::core, graspflow::types, graspflow_add_plugin()

# libgraspflow_custom.so in this build folder; graphs name it "custom".
graspflow_add_plugin(custom SOURCES median_depth.cpp LIBRARIES graspflow::types)
