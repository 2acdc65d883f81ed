# coordinator: owns the clock, the nodes' lifecycle and every output file.
# The probe math (pure functions on a particle state) needs only core and the scene structs.
add_library(coordinator_probes STATIC probes.cpp)
target_link_libraries(coordinator_probes PUBLIC granair_core PRIVATE granair_warnings)

# The rest: the session (session.hpp) and the rooms it orchestrates, each in its own file.
add_library(coordinator_lib STATIC session.cpp node_links.cpp advance.cpp node.cpp scene_to_setup.cpp
            handshake.cpp schedule.cpp recorder.cpp fault.cpp child_process.cpp progress_line.cpp
            summary.cpp output_dir.cpp memory_estimate.cpp
            array_checks.cpp lost_particles.cpp stale_reclaim.cpp wire_guard.cpp
            checkpoint.cpp node_command.cpp)
target_link_libraries(coordinator_lib PUBLIC granair_config granair_messaging granair_io
                      granair_node
                      coordinator_probes
                      PRIVATE nlohmann_json::nlohmann_json granair_warnings)

add_executable(coordinator main.cpp)
target_link_libraries(coordinator PRIVATE coordinator_lib CLI11::CLI11 granair_warnings)
