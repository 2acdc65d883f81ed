add_executable(io_unit_tests results_io_test.cpp)
target_link_libraries(io_unit_tests PRIVATE granair_io GTest::gtest_main granair_warnings)
gtest_discover_tests(io_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# Probe math (coordinator_probes) and the probe series / particle force in results.h5.
add_executable(probe_unit_tests probes_test.cpp)
target_link_libraries(probe_unit_tests PRIVATE coordinator_probes granair_io test_support GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(probe_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
