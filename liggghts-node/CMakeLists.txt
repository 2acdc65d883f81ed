# liggghts-node: a DEM node on LIGGGHTS 3.8 (Debian libliggghts-dev) and OpenMPI. deck.* is the
# scene mapping (plain C++), engine.* runs LIGGGHTS on every MPI rank, liggghts_solver.* is the
# NodeSolver; granair's particle filling and contact parameters come from dem-node's physics.
add_library(liggghts_deck STATIC deck.cpp)
target_link_libraries(liggghts_deck PUBLIC dem_physics granair_messaging PRIVATE granair_warnings)

add_library(liggghts_adapter STATIC engine.cpp liggghts_solver.cpp)
target_include_directories(liggghts_adapter SYSTEM PUBLIC ${LIGGGHTS_INCLUDE_DIR})
target_link_libraries(liggghts_adapter PUBLIC liggghts_deck granair_node ${LIGGGHTS_LIBRARY}
                      MPI::MPI_CXX PRIVATE granair_warnings)

add_executable(liggghts-node main.cpp lsan_suppressions.cpp)
target_link_libraries(liggghts-node PRIVATE liggghts_adapter granair_warnings)
