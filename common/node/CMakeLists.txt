# What every node process shares: handshake, heartbeats, the command loop, tracing, its CLI.
add_library(granair_node STATIC node_runtime.cpp node_solver.cpp trace.cpp scene_walls.cpp)
target_link_libraries(granair_node PUBLIC granair_messaging granair_geometry PRIVATE CLI11::CLI11 Threads::Threads
                      granair_warnings)
