graspflow_add_plugin(sim SOURCES plugin.cpp sim_source.cpp LIBRARIES graspflow_types graspflow_stages_sim)
