# Installing usvs (cmake --install build --prefix P), its CMake package (find_package(usvs CONFIG)
# gives usvs::servo, usvs::sim, usvs::bench and the per-layer targets) and a Debian package
# (cpack -G DEB). Included from the top-level CMakeLists.txt after the layers and the program.
#
#   P/bin/usvs                                   the program (finds P/share/usvs from its own path)
#   P/lib/libusvs_*.a                            the layer libraries
#   P/include/usvs/{servo,sim/...,bench/...}/*.h the public headers (#include "sim/imaging/slicer.h")
#   P/share/usvs/{scenes,meshes,suites}          the bundled data (bench/scene/bundled_data.h)
#   P/share/usvs/scripts/                        slurm_bench.sh, parallel_bench.sh, plot_*.py
#   P/lib/cmake/usvs/                            usvsConfig.cmake and the exported targets
include(CMakePackageConfigHelpers)

# Installing never builds (cmake --build first): cpack, run by the tests, then packages the build
# as it is instead of rebuilding whatever changed in the tree meanwhile.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)

# Per-layer targets, exported as usvs::<name>: the library's folder. usvs::servo is the paper's
# math; usvs::servo_motion, usvs::servo_segmentation and usvs::servo_intensity sit
# beside it.
set(usvs_layer_exports
  "usvs_servo|servo|servo"
  "usvs_servo_estimation|servo_estimation|servo/estimation"
  "usvs_servo_motion|servo_motion|servo/motion"
  "usvs_servo_segmentation|servo_segmentation|servo/segmentation"
  "usvs_servo_intensity|servo_intensity|servo/intensity"
  "usvs_sim_core|sim_core|sim/core"
  "usvs_mesh|mesh|sim/mesh"
  "usvs_imaging|imaging|sim/imaging"
  "usvs_arm|arm|sim/arm"
  "usvs_render|render|sim/render"
  "usvs_scene|scene|bench/scene"
  "usvs_loop|loop|bench/loop"
  "usvs_env|env|bench/env"
  "usvs_batch|batch|bench/batch"
  "usvs_video|video|bench/video"
  "usvs_cli|cli|bench/cli")
set(usvs_layer_targets "")
foreach(entry IN LISTS usvs_layer_exports)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 target)
  list(GET parts 1 export_name)
  list(GET parts 2 folder)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  add_library(usvs::${export_name} ALIAS ${target})
  list(APPEND usvs_layer_targets ${target})
  file(GLOB headers ${PROJECT_SOURCE_DIR}/${folder}/*.h)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/usvs/${folder} COMPONENT usvs)
endforeach()

# The umbrellas: usvs::sim (meshes, imaging, arm, rendering) and usvs::bench (scenes and
# episodes, batches, videos, the CLI glue); each brings the layers below it.
add_library(usvs_sim_umbrella INTERFACE)
target_link_libraries(usvs_sim_umbrella INTERFACE usvs_sim_core usvs_mesh usvs_imaging usvs_arm usvs_render)
add_library(usvs_bench_umbrella INTERFACE)
target_link_libraries(usvs_bench_umbrella INTERFACE usvs_sim_umbrella usvs_scene usvs_loop usvs_env usvs_batch usvs_video usvs_cli)
set_target_properties(usvs_sim_umbrella PROPERTIES EXPORT_NAME sim)
set_target_properties(usvs_bench_umbrella PROPERTIES EXPORT_NAME bench)
add_library(usvs::sim ALIAS usvs_sim_umbrella)
add_library(usvs::bench ALIAS usvs_bench_umbrella)

install(TARGETS usvs RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT usvs)
install(TARGETS ${usvs_layer_targets} usvs_sim_umbrella usvs_bench_umbrella EXPORT usvsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT usvs
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/usvs)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/meshes
        DESTINATION ${USVS_INSTALL_DATADIR} COMPONENT usvs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/bench/suites/ DESTINATION ${USVS_INSTALL_DATADIR}/suites COMPONENT usvs)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/slurm_bench.sh ${PROJECT_SOURCE_DIR}/scripts/parallel_bench.sh
                 ${PROJECT_SOURCE_DIR}/scripts/plot_bench.py ${PROJECT_SOURCE_DIR}/scripts/plot_trace.py
        DESTINATION ${USVS_INSTALL_DATADIR}/scripts COMPONENT usvs)

set(usvs_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/usvs)
install(EXPORT usvsTargets NAMESPACE usvs:: DESTINATION ${usvs_cmake_dir} COMPONENT usvs)
set(USVS_PACKAGE_HAS_OSMESA ${OSMESA_FOUND})
configure_package_config_file(${PROJECT_SOURCE_DIR}/scripts/cmake/usvsConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/usvsConfig.cmake
                              INSTALL_DESTINATION ${usvs_cmake_dir}
                              PATH_VARS USVS_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/usvsConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/usvsConfig.cmake ${PROJECT_BINARY_DIR}/usvsConfigVersion.cmake
        DESTINATION ${usvs_cmake_dir} COMPONENT usvs)

# cpack -G DEB (from the build folder): one package with the program, data, libraries, headers
# and CMake package, installed under /usr. Depends: the shared libraries the program links
# (readelf -d usvs | grep NEEDED, then dpkg -S). Building against it needs the -dev packages of
# the dependencies usvsConfig.cmake finds: Suggests.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME usvs)
set(CPACK_PACKAGE_VENDOR "usvs")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "2-D ultrasound probe visual servoing with image moments: simulator and benchmarks")
set(CPACK_PACKAGE_CONTACT "usvs maintainers <usvs@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "libc6 (>= 2.34), libstdc++6 (>= 12), libgcc-s1, libassimp5 (>= 5.2), libmujoco2.2.2, libosmesa6, libpng16-16, libgmp10")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "ffmpeg, python3-matplotlib, python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS
    "cmake, libeigen3-dev, libcgal-dev, libassimp-dev, libmujoco-dev, libqhull-dev, nlohmann-json3-dev, libpng-dev, libosmesa6-dev, pkg-config, slurm-client, parallel")
include(CPack)
