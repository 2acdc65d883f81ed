# Unit tests of the coordinator's pure parts.
# Probe math (coordinator_probes) and the probe series / particle force in results.h5.
add_executable(probe_unit_tests probes_test.cpp)
target_link_libraries(probe_unit_tests PRIVATE coordinator_probes granair_io test_support GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(probe_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# The coordinator's pure parts: node lifecycle, scene -> Setup, handshake rules, coupling
# schedule, the recorder's arithmetic.
add_executable(coordinator_unit_tests node_test.cpp scene_to_setup_test.cpp handshake_test.cpp
                                      schedule_test.cpp recorder_test.cpp input_checks_test.cpp
                                      split_scene_test.cpp node_command_test.cpp scene_keys_test.cpp
                                      lost_particles_test.cpp stale_reclaim_test.cpp)
target_link_libraries(coordinator_unit_tests PRIVATE coordinator_lib granair_io test_support
                      nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main granair_warnings)
gtest_discover_tests(coordinator_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
