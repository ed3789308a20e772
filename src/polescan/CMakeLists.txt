# Modules in layers, each using only the ones above it in this list.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(rig)
add_subdirectory(bundle)
add_subdirectory(mesh)
add_subdirectory(simulate)
add_subdirectory(decode)
