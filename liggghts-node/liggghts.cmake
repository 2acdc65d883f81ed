# Whether to build liggghts-node: GRANAIR_LIGGGHTS = AUTO (when LIGGGHTS and MPI are found), ON
# (fail without them) or OFF. Sets GRANAIR_HAVE_LIGGGHTS, LIGGGHTS_INCLUDE_DIR, LIGGGHTS_LIBRARY.
set(GRANAIR_LIGGGHTS AUTO CACHE STRING "Build liggghts-node on LIGGGHTS 3.8: AUTO, ON or OFF")
set_property(CACHE GRANAIR_LIGGGHTS PROPERTY STRINGS AUTO ON OFF)
set(GRANAIR_HAVE_LIGGGHTS OFF)
if(NOT GRANAIR_LIGGGHTS STREQUAL "OFF")
  # Debian's libliggghts-dev puts its headers in include/liggghts/.
  find_path(LIGGGHTS_INCLUDE_DIR liggghts/library.h)
  find_library(LIGGGHTS_LIBRARY liggghts)
  find_package(MPI COMPONENTS CXX)
  if(LIGGGHTS_INCLUDE_DIR AND LIGGGHTS_LIBRARY AND MPI_CXX_FOUND)
    set(GRANAIR_HAVE_LIGGGHTS ON)
    message(STATUS "liggghts-node: LIGGGHTS ${LIGGGHTS_LIBRARY}")
  elseif(GRANAIR_LIGGGHTS STREQUAL "ON")
    message(FATAL_ERROR "GRANAIR_LIGGGHTS=ON but LIGGGHTS (liggghts/library.h, libliggghts) or "
                        "MPI was not found: apt-get install libliggghts-dev libopenmpi-dev")
  else()
    message(STATUS "liggghts-node: not built (no LIGGGHTS or MPI; GRANAIR_LIGGGHTS=AUTO)")
  endif()
endif()
