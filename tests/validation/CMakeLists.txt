# Validation against analytic and published results (VALIDATION.md). CTest label: validation.
add_executable(contact_validation_tests contact_validation_test.cpp)
target_link_libraries(contact_validation_tests PRIVATE dem_physics GTest::gtest_main
                      granair_warnings)
gtest_discover_tests(contact_validation_tests PROPERTIES LABELS validation TIMEOUT 120)
