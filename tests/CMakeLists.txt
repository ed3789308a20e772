# Integration, format-conformance and end-to-end tests.

# Programs the tests run: Debian's python3 (with h5py and numpy) by path, and
# colmap and h5dump, which the tests call from PATH (colmap_roundtrip_test.cc,
# calibrate_cli.py, acquire_cli.py); missing ones fail here, not mid-test.
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
find_program(COLMAP_PROGRAM colmap REQUIRED)
find_program(H5DUMP_PROGRAM h5dump REQUIRED)
set(fixtures ${PROJECT_SOURCE_DIR}/format/fixtures)

# The format is readable without polescan: h5py following only format/capture-bundle.md.
add_test(NAME format/h5py_reader
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/read_with_h5py.py
                 ${fixtures}/valid/tiny2-uint8.h5 ${fixtures}/valid/tiny2-uint16-opencv-uv.h5)

# polescan-inspect --validate accepts every valid fixture and refuses every invalid one by path.
add_test(NAME format/inspect_fixtures
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/inspect_fixtures.py
                 $<TARGET_FILE:polescan-inspect> ${fixtures})

# Layering: HDF5 only in bundle/, CLI parsing only in tools/, modules use only lower layers.
add_test(NAME project/layering
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layering.py ${PROJECT_SOURCE_DIR})
# ... and fails on a copy of the tree with each rule broken by a planted include.
# No two classes share a name (one-definition rule, and a reader's sanity).
add_test(NAME project/class_names
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/class_names.py ${PROJECT_SOURCE_DIR})
add_test(NAME project/layering_planted
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layering_planted.py ${PROJECT_SOURCE_DIR})

# The decoder's AVX2 and AVX-512 kernels export nothing a generic caller could be linked to.
add_test(NAME decode/kernel_symbols
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/kernel_symbols.py ${CMAKE_NM}
                 "$<TARGET_OBJECTS:polescan_decode_kernels>"
         COMMAND_EXPAND_LISTS)

# Every tool answers --help and --version, and bad options exit 2.
add_test(NAME tools/common_flags
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/common_flags.py ${CMAKE_BINARY_DIR}/bin)

# Range bundles (format/range-bundle.md): samples written by polescan, then read
# with h5py following only the spec, and inspected with polescan-inspect.
add_executable(write_range_samples write_range_samples.cc)
target_link_libraries(write_range_samples PRIVATE polescan::bundle)
target_compile_options(write_range_samples PRIVATE ${POLESCAN_WARNINGS})
set_target_properties(write_range_samples PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
set(range_samples ${CMAKE_CURRENT_BINARY_DIR}/range-samples)
add_test(NAME format/range_samples
         COMMAND write_range_samples ${range_samples} ${PROJECT_SOURCE_DIR}/datasets/rigs)
set_tests_properties(format/range_samples PROPERTIES FIXTURES_SETUP range_samples)
add_test(NAME format/range_h5py_reader
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/read_range_with_h5py.py
                 ${range_samples}/range-tiny2.h5 ${range_samples}/range-tiny2-mixed.h5)
add_test(NAME format/inspect_range
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/inspect_range.py
                 $<TARGET_FILE:polescan-inspect> ${range_samples}/range-tiny2-mixed.h5 ${range_samples}/inspect)
set_tests_properties(format/range_h5py_reader format/inspect_range PROPERTIES FIXTURES_REQUIRED range_samples)

set_tests_properties(format/h5py_reader format/inspect_fixtures project/layering tools/common_flags decode/kernel_symbols
                     format/range_samples format/range_h5py_reader format/inspect_range
                     PROPERTIES TIMEOUT 300)
set_tests_properties(project/layering_planted PROPERTIES TIMEOUT 300)

# The simulator's default noise reproduces the paper's 2 mm at 1 m for a plain whole-stripe decode.
polescan_add_test(MODULE simulate NAME whole_stripe_accuracy SOURCES simulator_accuracy_test.cc
                  DEPS polescan::simulate polescan::decode)

# polescan-acquire: reproducible bytes, truth kept apart, clear errors.
add_test(NAME simulate/acquire_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/acquire_cli.py
                 $<TARGET_FILE:polescan-acquire> $<TARGET_FILE:polescan-inspect> ${PROJECT_SOURCE_DIR}/datasets/rigs)
set_tests_properties(simulate/acquire_cli PROPERTIES TIMEOUT 300)

# Sub-stripe decoding against the simulator's truth.
polescan_add_test(MODULE decode NAME accuracy SOURCES decode_accuracy_test.cc
                  DEPS polescan::simulate polescan::decode)

# polescan-import on a real capture (kamino410/procam-calibration, outside the project; skipped when absent):
# the bundle validates and decodes; the shipped calibration's figures are printed, not asserted.
polescan_add_test(MODULE import NAME kamino410 SOURCES import_kamino410_test.cc
                  DEPS polescan::import polescan::decode polescan::calib opencv_core opencv_imgproc opencv_calib3d)

# polescan-import through its command line: a valid bundle, identical bytes, one-line errors with exit 2.
add_test(NAME import/import_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/import_cli.py
                 $<TARGET_FILE:polescan-import> $<TARGET_FILE:polescan-inspect>)
set_tests_properties(import/import_cli PROPERTIES TIMEOUT 300 LABELS import)

# polescan-decode through its command line: same bytes at any thread count, dark stacks, bad input.
add_test(NAME decode/decode_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/decode_cli.py
                 $<TARGET_FILE:polescan-decode> $<TARGET_FILE:polescan-acquire> $<TARGET_FILE:polescan-inspect>
                 ${PROJECT_SOURCE_DIR}/datasets/rigs ${fixtures})
set_tests_properties(decode/decode_cli PROPERTIES TIMEOUT 300)

# Foreign light on the paper's rig: masked or right, never off by more than 5 mm.
add_test(NAME decode/interference
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/decode_interference.py
                 $<TARGET_FILE:polescan-decode> $<TARGET_FILE:polescan-acquire> ${PROJECT_SOURCE_DIR}/datasets/rigs)
set_tests_properties(decode/interference PROPERTIES TIMEOUT 300)

# The simulator's optics against the real kamino410 captures (outside the project; skipped when absent).
polescan_add_test(MODULE simulate NAME optics SOURCES simulator_optics_test.cc
                  DEPS polescan::simulate polescan::decode polescan::import polescan::calib opencv_core opencv_calib3d
                       opencv_imgproc)

# Decoding of the real kamino410 captures (outside the project; skipped when absent): the sub-stripe fits'
# precision, and the fallbacks covering every pixel the whole-stripe decode gets right, more accurately.
polescan_add_test(MODULE decode NAME kamino410 SOURCES decode_kamino410_test.cc
                  DEPS polescan::import polescan::decode polescan::calib opencv_core opencv_calib3d opencv_imgproc)

# Procam calibration recomputed from the real kamino410 captures, and the board's flatness (skipped when absent).
polescan_add_test(MODULE calib NAME kamino410 SOURCES calib_kamino410_test.cc
                  DEPS polescan::calib polescan::import polescan::decode opencv_core opencv_calib3d opencv_imgproc)

# The COLMAP text export of the paper's rig converted by `colmap model_converter` to binary and back:
# poses, lenses, points and tracks survive (fails, not skips, when colmap is missing).
polescan_add_test(MODULE calib NAME colmap_roundtrip SOURCES colmap_roundtrip_test.cc DEPS polescan::calib polescan::rig)

# The rig calibrated from a simulated cylinder capture against the true poses: the issue's targets on the
# paper's rig and with its poles moved by 10 cm and 10 degrees; misread and occluded markers rejected.
polescan_add_test(MODULE calib NAME cylinder SOURCES calib_cylinder_test.cc
                  DEPS polescan::calib polescan::simulate polescan::decode opencv_core opencv_imgproc opencv_aruco)

# polescan-calibrate through its command line: the calibration file, same bytes on a re-run, the COLMAP export
# through `colmap model_converter` and back, one-line errors with nothing written.
add_test(NAME calib/calibrate_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_cli.py
                 $<TARGET_FILE:polescan-calibrate> $<TARGET_FILE:polescan-decode> $<TARGET_FILE:polescan-acquire>
                 ${PROJECT_SOURCE_DIR}/datasets/rigs ${PROJECT_SOURCE_DIR}/datasets/targets/yamauchi2007-cylinder.json
                 ${PROJECT_SOURCE_DIR}/datasets/targets/charuco-8x6-60mm.json)
set_tests_properties(calib/calibrate_cli PROPERTIES TIMEOUT 300 LABELS calib)

# Camera and projector intrinsics from simulated ChArUco board captures, against the rig's true models.
polescan_add_test(MODULE calib NAME boards SOURCES calib_boards_test.cc
                  DEPS polescan::calib polescan::simulate polescan::decode)

# Fusion of a simulated body capture through the paper's rig, calibrated from the same session's cylinder:
# distance to the true surface, seams, what sway correction and the outlier tests do, bad input.
polescan_add_test(MODULE fuse NAME paper_rig SOURCES fuse_test.cc
                  DEPS polescan::fuse polescan::calib polescan::simulate polescan::decode polescan::body)

# polescan-fuse through its command line: the PLY of format/cloud.md, same bytes at any thread count, bad input.
add_test(NAME fuse/fuse_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/fuse_cli.py
                 $<TARGET_FILE:polescan-fuse> $<TARGET_FILE:polescan-decode> $<TARGET_FILE:polescan-acquire>
                 ${PROJECT_SOURCE_DIR}/datasets/rigs)
set_tests_properties(fuse/fuse_cli PROPERTIES TIMEOUT 300 LABELS fuse)
# Clouds sampled from known surfaces and distances to them, for the surface stage's tests and benchmark.
add_executable(surface_data surface_data.cc)
target_link_libraries(surface_data PRIVATE polescan::surface polescan::body nlohmann_json::nlohmann_json)
target_compile_options(surface_data PRIVATE ${POLESCAN_WARNINGS})
set_target_properties(surface_data PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# polescan-poisson-mesh through its command line: closed, same bytes at any thread count, provenance, trimming,
# one-line errors with nothing written.
add_test(NAME surface/poisson_mesh_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/poisson_mesh_cli.py
                 $<TARGET_FILE:polescan-poisson-mesh> $<TARGET_FILE:surface_data>)
set_tests_properties(surface/poisson_mesh_cli PROPERTIES TIMEOUT 300 LABELS surface)

# A user's own body mesh through polescan-acquire and polescan-plan: units, facing and height checked, no misleading figure.
add_test(NAME simulate/mesh_subjects
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mesh_subjects.py
                 $<TARGET_FILE:polescan-acquire> $<TARGET_FILE:polescan-plan> $<TARGET_FILE:polescan-body>
                 ${PROJECT_SOURCE_DIR}/datasets/rigs)
set_tests_properties(simulate/mesh_subjects PROPERTIES TIMEOUT 300 LABELS simulate)

# A MakeHuman body (outside the project; skipped when absent) through every stage with --truth DIR: the reported
# figures match an independent computation against the posed truth.
add_test(NAME fuse/truth_frames
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/truth_frames.py
                 $<TARGET_FILE:polescan-acquire> $<TARGET_FILE:polescan-decode> $<TARGET_FILE:polescan-calibrate>
                 $<TARGET_FILE:polescan-fuse> $<TARGET_FILE:polescan-poisson-mesh> ${PROJECT_SOURCE_DIR}/datasets/rigs
                 ${PROJECT_SOURCE_DIR}/datasets/targets ${PROJECT_SOURCE_DIR}/../shared/data)
set_tests_properties(fuse/truth_frames PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS fuse)

# Landmarks on any standing body mesh (measure/landmarks.h) against the generator's, and on the MakeHuman bodies.
polescan_add_test(MODULE measure NAME landmarks SOURCES landmarks_test.cc
                  DEPS polescan::measure polescan::body polescan::simulate)

# Every tool's summary on a one-slot rig with an empty view: no share above 100%, no statistic of zero points.
add_test(NAME simulate/summaries
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/summaries.py
                 $<TARGET_FILE:polescan-acquire> $<TARGET_FILE:polescan-inspect> $<TARGET_FILE:polescan-decode>
                 $<TARGET_FILE:polescan-calibrate> $<TARGET_FILE:polescan-fuse> $<TARGET_FILE:polescan-poisson-mesh>
                 $<TARGET_FILE:polescan-plan> ${PROJECT_SOURCE_DIR}/datasets/rigs ${PROJECT_SOURCE_DIR}/datasets/targets)
set_tests_properties(simulate/summaries PROPERTIES TIMEOUT 600 LABELS simulate)

# Every tool's --summary FILE.json on small inputs validates against format/summary.schema.json.
add_test(NAME tools/summary_schema
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/summary_schema.py ${CMAKE_BINARY_DIR}/bin
                 $<TARGET_FILE:surface_data> ${PROJECT_SOURCE_DIR}/datasets/rigs ${PROJECT_SOURCE_DIR}/datasets/targets)
set_tests_properties(tools/summary_schema PROPERTIES TIMEOUT 600 LABELS tools)

# polescan-make-template rebuilds the shipped body template byte for byte; bad options refused.
add_test(NAME fit/make_template_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/make_template_cli.py
                 $<TARGET_FILE:polescan-make-template> ${PROJECT_SOURCE_DIR}/datasets/templates)
set_tests_properties(fit/make_template_cli PROPERTIES TIMEOUT 300 LABELS fit)

# polescan-fit-model and polescan-measure through their command lines: the template fitted to a sampled body within
# 1 mm, same bytes at any thread count; the measurements as JSON and CSV; an empty cloud, a column, two people, a
# person cut off at the knees refused with nothing written.
add_test(NAME fit/fit_model_cli
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/fit_model_cli.py
                 $<TARGET_FILE:polescan-fit-model> $<TARGET_FILE:surface_data> $<TARGET_FILE:polescan-measure>)
set_tests_properties(fit/fit_model_cli PROPERTIES TIMEOUT 300 LABELS fit)

# The farm (docs/farm.md): a small simulated study through make, incremental by
# content, byte-identical across -j, threads, folders, kill -9 and Slurm.
add_test(NAME farm/farm_study
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/farm_study.py ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
set_tests_properties(farm/farm_study PROPERTIES TIMEOUT 900 LABELS farm)
