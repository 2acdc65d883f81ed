add_executable(dem_unit_tests particle_filling_test.cpp dem_model_test.cpp neighbor_build_test.cpp
                              state_io_test.cpp periodic_test.cpp team_choice_test.cpp)
target_link_libraries(dem_unit_tests PRIVATE dem_physics GTest::gtest_main granair_warnings)
gtest_discover_tests(dem_unit_tests PROPERTIES LABELS unit TIMEOUT 120)
