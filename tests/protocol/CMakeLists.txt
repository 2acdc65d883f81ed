# Protocol integration tests: real processes (coordinator, dem-node, cfd-node, fault_node)
# over real ZeroMQ sockets, each test in its own temp dir with its own ipc endpoint.
add_executable(protocol_tests protocol_test.cpp)
target_link_libraries(protocol_tests PRIVATE test_support granair_io nlohmann_json::nlohmann_json
                      GTest::gtest_main granair_warnings)
add_dependencies(protocol_tests coordinator dem-node cfd-node fault_node)
gtest_discover_tests(protocol_tests PROPERTIES LABELS protocol TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)
