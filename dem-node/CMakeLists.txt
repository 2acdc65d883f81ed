# dem-node: the particle solver. physics/ is plain C++ + Eigen (no messaging); dem_adapter
# translates protocol messages to and from it; main.cpp is the executable.
add_library(
  dem_physics STATIC
  physics/cell_grid.cpp
  physics/contact_batch.cpp
  physics/contact_histories.cpp
  physics/contact_model.cpp
  physics/dem_model.cpp
  physics/diagnostics.cpp
  physics/fluid_forces.cpp
  physics/force_pass.cpp
  physics/integrator.cpp
  physics/neighbor_build.cpp
  physics/pair_search.cpp
  physics/pair_search_periodic.cpp
  physics/pair_sweep.cpp
  physics/particle_filling.cpp
  physics/particles.cpp
  physics/state_io.cpp
  physics/sweep_bound.cpp
  physics/team_choice.cpp
  physics/thread_ranges.cpp
  physics/wall_candidates.cpp)
target_link_libraries(dem_physics PUBLIC granair_core granair_geometry OpenMP::OpenMP_CXX
                      PRIVATE granair_warnings)

add_library(dem_adapter STATIC dem_adapter.cpp)
target_link_libraries(dem_adapter PUBLIC dem_physics granair_node PRIVATE granair_warnings)

add_executable(dem-node main.cpp)
target_link_libraries(dem-node PRIVATE dem_adapter granair_warnings)


# Two flags that change no result: the DEM reads no errno (std::sqrt becomes one instruction,
# without a branch to the library call for negative arguments) and enables no floating-point
# traps (so the compiler may evaluate both sides of a select, which lets it vectorise the
# branch-free contact law). IEEE rounding, NaN and inf propagation and std::isfinite are as
# before, unlike -ffast-math.
target_compile_options(dem_physics PRIVATE -fno-math-errno -fno-trapping-math)
