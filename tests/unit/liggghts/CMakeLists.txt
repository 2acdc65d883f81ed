# liggghts-node's scene mapping (liggghts-node/deck.hpp), without LIGGGHTS: wall meshes against
# the shapes' own geometry, contact coefficients against the damped oscillator's restitution.
add_executable(liggghts_unit_tests deck_test.cpp)
target_link_libraries(liggghts_unit_tests PRIVATE liggghts_deck GTest::gtest_main granair_warnings)
gtest_discover_tests(liggghts_unit_tests PROPERTIES LABELS unit TIMEOUT 120)
