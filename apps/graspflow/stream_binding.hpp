// Binding a graph to a stream: `graspflow run GRAPH --stream PATH` puts a source node (and, for sources
// whose colour and depth have separate clocks, a `sync` node) in front of the graph and wires the graph's
// inputs to their outputs by name. The graph file itself stays source-agnostic.
#pragma once

#include <string>
#include <vector>

#include "graspflow/core/graspflow.hpp"

namespace gf::cli {

// The source stage for PATH: a folder with rgb.txt/depth.txt -> tum_source; a .pcd file or a folder of them
// -> pcd_source; a .json world -> sim_source; a .bag -> rosbag_source (plugin `ros`). Empty (and a
// diagnostic) when nothing fits.
std::string pick_source(const std::string& path, std::vector<Diagnostic>& diags);

// Adds node `source` (and `sync`) to `spec`, rewires graph inputs to them and clears spec.inputs.
void bind_stream(GraphSpec& spec, const std::string& path, const std::string& source_stage,
                 PluginLoader& loader, std::vector<Diagnostic>& diags);

}  // namespace gf::cli
