# cfd-node: the gas solver. physics/ is plain C++ + Eigen; cfd_adapter translates protocol
# messages; main.cpp is the executable.
add_library(cfd_physics STATIC physics/drag.cpp physics/void_fraction.cpp
                               physics/gas_solver.cpp physics/gas_boundaries.cpp
                               physics/pressure_multigrid.cpp
                               physics/particle_coupling.cpp
                               physics/state_io.cpp)
target_link_libraries(cfd_physics PUBLIC granair_core granair_geometry PRIVATE granair_warnings)

add_library(cfd_adapter STATIC cfd_adapter.cpp)
target_link_libraries(cfd_adapter PUBLIC cfd_physics granair_node PRIVATE granair_warnings)

add_executable(cfd-node main.cpp)
target_link_libraries(cfd-node PRIVATE cfd_adapter granair_warnings)
