# Validation against analytic and published results (VALIDATION.md). CTest label: validation.
add_executable(contact_validation_tests contact_validation_test.cpp)
target_link_libraries(contact_validation_tests PRIVATE dem_physics GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(contact_validation_tests PROPERTIES LABELS validation TIMEOUT 120)

# The DEM model through DemModel with SDF walls (issue 3, point 8): impacts, oblique impacts,
# energy, moving walls, edges and corners. Light: ~5 s in Release, ~15 s under ASan.
add_executable(dem_validation_tests dem_validation_test.cpp)
target_link_libraries(dem_validation_tests PRIVATE dem_physics granair_geometry
                      GTest::gtest_main granair_warnings)
gtest_discover_tests(dem_validation_tests PROPERTIES LABELS validation TIMEOUT 300)

# Hopper discharge (Beverloo) and angle of repose: 3000 particles over ~2e5 steps each, 60-90 s
# of CPU each in Release on one core. Under the sanitizers (-O1 plus instrumentation, ~10-20x
# slower) they would take far longer than CI allows, and they exercise no code path the light
# suite above does not, so they are built only without GRANAIR_SANITIZE.
if(NOT GRANAIR_SANITIZE)
  add_executable(dem_flow_validation_tests dem_flow_validation_test.cpp)
  target_link_libraries(dem_flow_validation_tests PRIVATE dem_physics granair_geometry
                        GTest::gtest_main granair_warnings)
  gtest_discover_tests(dem_flow_validation_tests PROPERTIES LABELS validation TIMEOUT 300)
endif()

# The gas solver (cfd-node/physics/gas_solver.hpp): Poiseuille order, mass conservation with a
# moving void-fraction blob, Ergun packed bed, SDF-IBM channel. A few seconds in Release.
add_executable(cfd_validation_tests cfd_validation_test.cpp)
target_link_libraries(cfd_validation_tests PRIVATE cfd_physics granair_geometry GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(cfd_validation_tests PROPERTIES LABELS validation TIMEOUT 300)

# Coupled DEM-CFD (cfd_coupling_validation_test.cpp): settling sphere (Schiller-Naumann terminal
# velocity), fixed bed of particles (Ergun), momentum exchange identity. A few seconds in Release.
add_executable(cfd_coupling_validation_tests cfd_coupling_validation_test.cpp)
target_link_libraries(cfd_coupling_validation_tests PRIVATE cfd_physics dem_physics granair_geometry
                      GTest::gtest_main granair_warnings)
gtest_discover_tests(cfd_coupling_validation_tests PROPERTIES LABELS validation TIMEOUT 300)

# Test 4 of the same file (-DGRANAIR_COUPLING_FLUIDIZATION selects it): 400 particles two-way
# coupled to the gas under a ramped inlet, 1e5 DEM steps, ~7 s in Release; under the sanitizers
# ~10x slower, and it adds no code path beyond tests 1-3, so only without GRANAIR_SANITIZE.
if(NOT GRANAIR_SANITIZE)
  add_executable(cfd_fluidization_validation_tests cfd_coupling_validation_test.cpp)
  target_compile_definitions(cfd_fluidization_validation_tests PRIVATE
                             GRANAIR_COUPLING_FLUIDIZATION)
  target_link_libraries(cfd_fluidization_validation_tests PRIVATE cfd_physics dem_physics
                        granair_geometry GTest::gtest_main granair_warnings)
  gtest_discover_tests(cfd_fluidization_validation_tests PROPERTIES LABELS validation TIMEOUT 300)
endif()
