# Modules in layers, each using only the ones above it in this list
# (tests/layering.py checks the includes).
# base
add_subdirectory(util)
add_subdirectory(geometry)
# data
add_subdirectory(rig)
add_subdirectory(bundle)
add_subdirectory(range)
add_subdirectory(mesh)
# shared
add_subdirectory(measure)
add_subdirectory(body)
# stages
add_subdirectory(simulate)
add_subdirectory(import)
add_subdirectory(decode)
add_subdirectory(calib)
add_subdirectory(fuse)
add_subdirectory(surface)
add_subdirectory(fit)
# orchestration: runs the stages as processes, includes none of them
add_subdirectory(farm)
