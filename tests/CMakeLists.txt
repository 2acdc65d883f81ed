# Test suites. CTest labels: unit, protocol, system, validation, conformance, stability (the
# numerical extremes: tests/stability); every test has a TIMEOUT.
#
# Optional parts, chosen at configure time (-D<option>=ON|OFF). Each is a long run that adds no
# code path beyond the rest of its suite; under GRANAIR_SANITIZE (-O1 plus instrumentation, 10-25x
# slower: the asan preset) each would take far longer than CI allows, so they default to OFF
# there and to ON otherwise.
if(GRANAIR_SANITIZE)
  set(granair_long_tests_default OFF)
else()
  set(granair_long_tests_default ON)
endif()
option(GRANAIR_VALIDATION_DEM_FLOW
       "Validation: hopper discharge (Beverloo) and angle of repose, 3000 particles each; the coarse-grained hopper"
       ${granair_long_tests_default})
option(GRANAIR_VALIDATION_FLUIDIZATION
       "Validation: onset of fluidization, 400 particles two-way coupled to the gas"
       ${granair_long_tests_default})
option(GRANAIR_SYSTEM_DIE_FILLING
       "System: the die-filling scenes (vacuum and air) end to end, shortened"
       ${granair_long_tests_default})
option(GRANAIR_SYSTEM_WHOLE_POUR
       "System: configs/pour_box.yaml's whole pour to rest (OFF: its first 0.05 s only)"
       ${granair_long_tests_default})

foreach(d unit/config unit/io unit/messaging unit/dem unit/geometry unit/cfd unit/coordinator)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
if(GRANAIR_HAVE_LIGGGHTS)  # liggghts-node's mapping (unit) and runs (system/liggghts)
  add_subdirectory(unit/liggghts)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/support/CMakeLists.txt)
  add_subdirectory(support)
  add_subdirectory(protocol)
  add_subdirectory(system)
  add_subdirectory(validation)
  add_subdirectory(stability)
  add_subdirectory(conformance)
endif()
# liggghts-node against the conformance suite (one rank: under mpirun the Hello's pid is rank
# 0's, not that of the mpirun the suite spawned, which its handshake check fails by design).
if(GRANAIR_HAVE_LIGGGHTS AND COMMAND granair_add_conformance)
  granair_add_conformance(liggghts-node dem $<TARGET_FILE:liggghts-node>)
endif()

# The code follows .clang-format. clang-format is installed by tools/granair.sh.
find_program(CLANG_FORMAT NAMES clang-format clang-format-14 REQUIRED)
file(GLOB_RECURSE granair_sources RELATIVE ${GRANAIR_ROOT} CONFIGURE_DEPENDS
     ${GRANAIR_ROOT}/common/*.[ch]pp ${GRANAIR_ROOT}/dem-node/*.[ch]pp
     ${GRANAIR_ROOT}/cfd-node/*.[ch]pp ${GRANAIR_ROOT}/liggghts-node/*.[ch]pp
     ${GRANAIR_ROOT}/coordinator/*.[ch]pp
     ${GRANAIR_ROOT}/tests/*.[ch]pp ${GRANAIR_ROOT}/bench/*.[ch]pp ${GRANAIR_ROOT}/fuzz/*.[ch]pp)
add_test(NAME ClangFormat.SourcesFollowDotClangFormat
         COMMAND ${CLANG_FORMAT} --dry-run --Werror ${granair_sources}
         WORKING_DIRECTORY ${GRANAIR_ROOT})
set_tests_properties(ClangFormat.SourcesFollowDotClangFormat PROPERTIES LABELS unit TIMEOUT 120)
