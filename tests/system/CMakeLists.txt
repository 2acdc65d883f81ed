# System tests: whole runs of the shipped scenes, outputs read back from real files.
add_executable(system_tests system_test.cpp)
target_link_libraries(system_tests PRIVATE test_support granair_io nlohmann_json::nlohmann_json
                      GTest::gtest_main granair_warnings)
add_dependencies(system_tests coordinator dem-node cfd-node)
gtest_discover_tests(system_tests PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)
