# Unit tests of the scene schema and loader (common/config).
add_executable(config_unit_tests scene_loader_test.cpp)
target_link_libraries(config_unit_tests PRIVATE granair_config GTest::gmock GTest::gtest_main
                      granair_warnings)
# The reference test compares docs/scene.md in the source tree with scene_reference_markdown().
target_compile_definitions(config_unit_tests PRIVATE GRANAIR_SOURCE_DIR="${GRANAIR_ROOT}")
gtest_discover_tests(config_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
