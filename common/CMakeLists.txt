# Common libraries; dependencies point one way: core <- config, geometry, messaging, io <- node.
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(config)
add_subdirectory(messaging)
add_subdirectory(io)
add_subdirectory(node)
