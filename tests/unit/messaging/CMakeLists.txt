add_executable(messaging_unit_tests endpoint_test.cpp decoder_limits_test.cpp model_options_test.cpp)
target_link_libraries(messaging_unit_tests PRIVATE granair_messaging granair_config test_support
                      GTest::gtest_main granair_warnings)
gtest_discover_tests(messaging_unit_tests PROPERTIES LABELS unit TIMEOUT 60)
