# liggghts-node's scene mapping (liggghts-node/deck.hpp): wall meshes against the shapes' own
# geometry, contact coefficients against the damped oscillator's restitution; the walls'
# velocity expressions evaluated by LIGGGHTS itself; the node config's deck through the solver in
# process, on one MPI rank.
add_executable(liggghts_unit_tests deck_test.cpp motion_expression_test.cpp deck_config_test.cpp
                                   ${GRANAIR_ROOT}/liggghts-node/lsan_suppressions.cpp)
target_link_libraries(liggghts_unit_tests PRIVATE liggghts_adapter GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(liggghts_unit_tests PROPERTIES LABELS unit TIMEOUT 120)
