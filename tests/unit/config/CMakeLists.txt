# Unit tests of the scene schema and loader (common/config), and of its layers: the document,
# validation, the time-step rule (common/core/time_step.hpp), the schedule and the enum tables.
add_executable(config_unit_tests scene_loader_test.cpp document_test.cpp validation_test.cpp
               time_step_test.cpp schedule_test.cpp scene_choices_test.cpp bounded_input_test.cpp
               included_files_test.cpp node_files_test.cpp coarse_grain_test.cpp
               cell_size_rule_test.cpp knobs_test.cpp)
# yaml-cpp: the document layer's header (document.hpp) holds YAML nodes.
target_link_libraries(config_unit_tests PRIVATE granair_config yaml-cpp GTest::gmock
                      GTest::gtest_main granair_warnings)
# The reference test compares docs/scene.md in the source tree with scene_reference_markdown().
target_compile_definitions(config_unit_tests PRIVATE GRANAIR_SOURCE_DIR="${GRANAIR_ROOT}")
gtest_discover_tests(config_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
