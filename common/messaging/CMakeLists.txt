# The only library that includes zmq.hpp; it frames, checksums and counts every message.
add_library(granair_messaging STATIC array.cpp message.cpp endpoint.cpp shm_pool.cpp curve.cpp
            build_id.cpp)
target_link_libraries(granair_messaging PUBLIC granair_core granair_proto
                      PRIVATE cppzmq PkgConfig::XXHASH granair_warnings)
