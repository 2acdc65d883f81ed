# granair_config: the scene file, loaded in layers (scene_loader.cpp names them): the generic
# document layers (schema, document, suggestions, validation, values) and the scene's own (its
# schema and enum tables, the time and schedule rules, the builder), plus the reference
# (docs/scene.md) rendered from the schema.
add_library(granair_config STATIC
            format.cpp schema.cpp document.cpp suggestions.cpp validation.cpp
            scene_schema.cpp schedule.cpp positions_file.cpp node_files.cpp scene_builder.cpp scene_periodic.cpp scene_loader.cpp
            cell_size_rule.cpp radius_words.cpp fidelity.cpp
            scene_reference.cpp)
target_link_libraries(granair_config PUBLIC granair_core PRIVATE yaml-cpp granair_warnings)
