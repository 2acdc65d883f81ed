# Walls as signed distance functions: primitives, CSG, rigid transforms, motion, sampled grids and
# the die-filling geometry. Depends on core only.
add_library(granair_geometry STATIC sdf.cpp primitives.cpp csg.cpp rigid_transform.cpp motion.cpp
            sampled_sdf.cpp die_filling.cpp)
target_link_libraries(granair_geometry PUBLIC granair_core PRIVATE granair_warnings)
