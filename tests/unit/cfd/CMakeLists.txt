add_executable(cfd_unit_tests drag_test.cpp void_fraction_test.cpp pressure_multigrid_test.cpp
                              particle_coupling_test.cpp gas_state_test.cpp
                              void_fraction_walls_test.cpp void_fraction_periodic_test.cpp
                              cfd_adapter_test.cpp)
target_link_libraries(cfd_unit_tests PRIVATE cfd_physics cfd_adapter GTest::gmock GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(cfd_unit_tests PROPERTIES LABELS unit TIMEOUT 120)
