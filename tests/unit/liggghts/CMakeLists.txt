# liggghts-node's scene mapping (liggghts-node/deck.hpp), without LIGGGHTS: wall meshes against
# the shapes' own geometry, contact coefficients against the damped oscillator's restitution.
# motion_expression_test evaluates the walls' velocity expressions with LIGGGHTS itself.
add_executable(liggghts_unit_tests deck_test.cpp motion_expression_test.cpp deck_config_test.cpp)
target_link_libraries(liggghts_unit_tests PRIVATE liggghts_adapter GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(liggghts_unit_tests PROPERTIES LABELS unit TIMEOUT 120)
