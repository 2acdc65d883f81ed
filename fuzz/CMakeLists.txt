# libFuzzer harnesses (docs/tests.md, "Fuzzing"). Everything here, the libraries included, is
# compiled with coverage instrumentation and ASan + UBSan; only the harnesses link libFuzzer's
# main. Built by the "fuzz" preset (clang++) in place of the programs and tests.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GRANAIR_FUZZ needs clang++ (libFuzzer): use the 'fuzz' preset")
endif()
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)

add_subdirectory(${GRANAIR_ROOT}/proto ${CMAKE_BINARY_DIR}/proto)
add_subdirectory(${GRANAIR_ROOT}/common/core ${CMAKE_BINARY_DIR}/common/core)
add_subdirectory(${GRANAIR_ROOT}/common/config ${CMAKE_BINARY_DIR}/common/config)
add_subdirectory(${GRANAIR_ROOT}/common/messaging ${CMAKE_BINARY_DIR}/common/messaging)

# envelope_fuzzer: multipart frames -> Endpoint::receive -> the payload and array checks.
add_executable(envelope_fuzzer envelope_fuzzer.cpp)
target_link_libraries(envelope_fuzzer PRIVATE granair_messaging granair_warnings)
target_link_options(envelope_fuzzer PRIVATE -fsanitize=fuzzer)
# scene_fuzzer: YAML text (+ "#set" overrides) -> load_scene_text.
add_executable(scene_fuzzer scene_fuzzer.cpp)
target_link_libraries(scene_fuzzer PRIVATE granair_config granair_warnings)
target_link_options(scene_fuzzer PRIVATE -fsanitize=fuzzer)
# envelope_seeds: writes real messages (sent by an Endpoint) as envelope_fuzzer inputs.
add_executable(envelope_seeds envelope_seeds.cpp)
target_link_libraries(envelope_seeds PRIVATE granair_messaging cppzmq granair_warnings)
target_link_options(envelope_seeds PRIVATE -fsanitize=fuzzer-no-link)

# CI's bounded runs (ctest --preset fuzz, label "fuzz"): each harness replays its corpus in
# fuzz/corpus/<harness>/, then mutates it for GRANAIR_FUZZ_SECONDS. New inputs go to a scratch
# corpus in the build tree (the repository's stays as committed), a crashing input to
# fuzz-artifacts/. Any crash, leak, sanitizer report or input over the RSS limit fails the test.
set(GRANAIR_FUZZ_SECONDS 60 CACHE STRING "seconds each harness mutates in ctest")
foreach(harness envelope_fuzzer scene_fuzzer)
  set(scratch ${CMAKE_BINARY_DIR}/fuzz-corpus/${harness})
  file(MAKE_DIRECTORY ${scratch} ${CMAKE_BINARY_DIR}/fuzz-artifacts)
  add_test(NAME ${harness}
           COMMAND ${harness} -max_total_time=${GRANAIR_FUZZ_SECONDS} -rss_limit_mb=2048
                   -timeout=30 -print_final_stats=1
                   -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-artifacts/${harness}-
                   ${scratch} ${GRANAIR_ROOT}/fuzz/corpus/${harness})
  math(EXPR limit "${GRANAIR_FUZZ_SECONDS} + 120")
  set_tests_properties(${harness} PROPERTIES LABELS fuzz TIMEOUT ${limit})
endforeach()
