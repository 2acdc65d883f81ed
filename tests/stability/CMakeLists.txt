# Stability at the extremes (docs/tests.md, "Stability at the extremes"). CTest label:
# stability. Each case probes a numerical extreme against an independent reference: no NaN,
# energy bounded, no particle lost, the documented accuracy; what the method cannot handle is
# refused before the run with a message naming the key.

# The drag laws over Re 1e-8 to 1e4 and eps 0.36 to 1, the switch at 0.8 with and without the
# blend (gas.drag: gidaspow_blended). Under a second in Release.
add_executable(drag_stability_tests drag_stability_test.cpp)
target_link_libraries(drag_stability_tests PRIVATE cfd_physics GTest::gtest_main granair_warnings)
gtest_discover_tests(drag_stability_tests PROPERTIES LABELS stability TIMEOUT 120)

# The void fraction of an expanding FCC block from eps = 0.36 to ~1 (both models) and its drag.
add_executable(void_fraction_stability_tests void_fraction_stability_test.cpp)
target_link_libraries(void_fraction_stability_tests PRIVATE cfd_physics GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(void_fraction_stability_tests PROPERTIES LABELS stability TIMEOUT 120)

# The gas at its CFL limit: every step advance(max_dt()), 300 steps of a 3456-cell duct.
add_executable(gas_stability_tests gas_stability_test.cpp)
target_link_libraries(gas_stability_tests PRIVATE cfd_physics granair_geometry GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(gas_stability_tests PROPERTIES LABELS stability TIMEOUT 300)

# The DEM through DemModel: restitution 0.01 to 1, friction 0 and >= 1, a fast wall into a packed
# bed, the die-filling shoe over the die at 0.1 and 1 m/s (~7 s unloaded, 16 s beside other
# work), and the dense sheared bed at 0.95 t_c/20 over 1e5 steps (288 spheres, ~2-5 s). Under
# GRANAIR_SANITIZE (10-25x slower) those two would take minutes; they run code paths the others
# and the validation suite run too, so they are skipped there (as the long tests of
# tests/CMakeLists.txt).
add_executable(dem_stability_tests dem_stability_test.cpp)
target_link_libraries(dem_stability_tests PRIVATE dem_physics granair_geometry test_geometry
                      GTest::gtest_main granair_warnings)
if(GRANAIR_SANITIZE)
  target_compile_definitions(dem_stability_tests PRIVATE GRANAIR_STABILITY_SHORT)
endif()
gtest_discover_tests(dem_stability_tests PROPERTIES LABELS stability TIMEOUT 300)

# The scene loader's refusals at the extremes (e = 0, dem.dt over t_c/20, a coarse-grain parcel
# that does not fit): each message names the key, says why and what to change.
add_executable(scene_stability_tests scene_stability_test.cpp)
target_link_libraries(scene_stability_tests PRIVATE granair_config GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(scene_stability_tests PROPERTIES LABELS stability TIMEOUT 60)

# The coupling interval of the order of the particle's relaxation time, through the coordinator
# and both nodes (the settling sphere): two runs of a few seconds each; and a bed at the packing
# limit blown apart (eps 0.36 to 1 in a moving coupled scene): ~5 s.
add_executable(coupled_stability_tests coupled_stability_test.cpp)
target_link_libraries(coupled_stability_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(coupled_stability_tests coordinator dem-node cfd-node)
gtest_discover_tests(coupled_stability_tests PROPERTIES LABELS stability TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)
