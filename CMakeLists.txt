cmake_minimum_required(VERSION 3.22)
project(usvs VERSION 0.1.0 LANGUAGES CXX)

# usvs: 2-D ultrasound probe visual servoing with image moments (Mebarki, Krupa, Chaumette 2010).
# Modules: servo/ (pure Eigen math) <- sim/ (MuJoCo, assimp, OSMesa adapters) <- bench/ (episodes,
# batches, videos, CLI). Each role folder inside them is one static library (the layer list below);
# tests/ mirrors the tree with one executable per role.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(USVS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(USVS_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(USVS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer harnesses (tests/fuzz/), opt-in; needs clang: CC=clang CXX=clang++ -DUSVS_FUZZ=ON.
option(USVS_FUZZ "Build the libFuzzer harnesses fuzz_mesh_loader and fuzz_scene_parser (clang)" OFF)

if(USVS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(USVS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "USVS_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  # Libraries get coverage instrumentation and the sanitizers; the harnesses link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(CGAL REQUIRED)  # mesh repair (sim/mesh/mesh_repair.cc) and the reference slicer of bench/perf/sensing_benchmark
find_package(assimp CONFIG REQUIRED)
find_package(mujoco CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)

# Install layout (scripts/cmake/usvs_install.cmake installs into it): share/usvs for the data,
# lib/python3/dist-packages for the Python module (Debian's layout).
include(GNUInstallDirs)
set(USVS_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/usvs" CACHE STRING "Where the bundled data is installed, relative to the prefix")
set(USVS_INSTALL_PYTHONDIR "lib/python3/dist-packages" CACHE STRING "Where the Python package usvs is installed, relative to the prefix")

# GCC 12 raises false -Wmaybe-uninitialized and -Wrestrict inside Eigen and libstdc++ headers.
# -Wmissing-field-initializers flags every member a designated initializer leaves to its default,
# which the declared tables (bench/scene/config_schema.h) do by design.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized -Wno-restrict
                    -Wno-missing-field-initializers)

# --- The layers, one library per role; each links only what that role needs. ---
#   servo                           pure math on Eigen (moments, features, L, law)
#   servo/estimation, servo/motion, servo/segmentation, servo/intensity <- servo
#                                   the model-free normal estimator; organ motion and compensation;
#                                   the polar snake; the intensity-based law
#   sim/core                        the input error every adapter throws (header only)
#   sim/mesh    <- servo            meshes: welding and checks, files (assimp), shapes, face tree, copies
#   sim/imaging <- sim/mesh         the probe's image: slicer, imager, contour noise
#   sim/arm     <- sim/mesh         the MuJoCo arm holding the probe
#   sim/render  <- sim/arm          off-screen rendering (OSMesa + MuJoCo), 2-D canvas, PNG, ffmpeg
#   bench/scene <- imaging, arm     scenes: their fields, schema, targets, motion, bundled data
#   bench/loop  <- bench/scene      the closed loop: sensing, law, episodes and their logs (no OSMesa)
#   bench/env   <- bench/loop       the agent's view: one env, vectorised envs, the worker pool
#   bench/batch <- bench/loop       suites, batches, results, statistics, merge
#   bench/video <- loop, render     episode videos and the trace reader
#   bench/cli   <- everything       the usvs program and its subcommands' glue
#   bench/perf                      the Google Benchmark programs
# scripts/check_layering.cmake enforces the same picture on the #includes at every build.
add_custom_target(check_layering ALL
  COMMAND ${CMAKE_COMMAND} -DUSVS_ROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake
  COMMENT "Checking the include layering (scripts/check_layering.cmake)"
  VERBATIM)

# usvs_add_layer(NAME FOLDER): a static library of FOLDER/*.cc (an interface library when the
# folder has headers only), with includes rooted at the project root (#include
# "sim/imaging/slicer.h"), built after the layering check.
function(usvs_add_layer name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${folder}/*.cc)
  list(FILTER sources EXCLUDE REGEX ".*/(usvs_main|.*_benchmark)\\.cc$")
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/usvs>)
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/usvs>)
  endif()
  add_dependencies(${name} check_layering)
endfunction()

usvs_add_layer(usvs_servo servo)
target_link_libraries(usvs_servo PUBLIC Eigen3::Eigen)
# servo's roles beyond the paper's closed forms, pure math too: the model-free estimate of the
# normals (section V), organ motion and its compensation, contours found in images (the polar snake),
# and the image's intensities as features (the intensity-based law).
usvs_add_layer(usvs_servo_estimation servo/estimation)
target_link_libraries(usvs_servo_estimation PUBLIC usvs_servo)
usvs_add_layer(usvs_servo_motion servo/motion)
target_link_libraries(usvs_servo_motion PUBLIC usvs_servo)
usvs_add_layer(usvs_servo_segmentation servo/segmentation)
target_link_libraries(usvs_servo_segmentation PUBLIC usvs_servo)
usvs_add_layer(usvs_servo_intensity servo/intensity)
target_link_libraries(usvs_servo_intensity PUBLIC usvs_servo)

usvs_add_layer(usvs_sim_core sim/core)

usvs_add_layer(usvs_mesh sim/mesh)
target_link_libraries(usvs_mesh PUBLIC usvs_servo usvs_sim_core PRIVATE assimp::assimp CGAL::CGAL)

usvs_add_layer(usvs_imaging sim/imaging)
target_link_libraries(usvs_imaging PUBLIC usvs_mesh usvs_servo)
# The B-mode image's per-pixel loops (envelope, compression, attenuation) take square roots, which
# the compiler vectorises only when they need not set errno; the values are the same either way.
# -ffp-contract=off: the B-mode speckle's AVX2 and baseline versions (sim/imaging/scatterer_field.h) must
# round alike, which an FMA contraction under -march flags would break.
target_compile_options(usvs_imaging PRIVATE -fno-math-errno -ffp-contract=off)

usvs_add_layer(usvs_arm sim/arm)
target_link_libraries(usvs_arm PUBLIC usvs_mesh usvs_servo usvs_sim_core PRIVATE mujoco::mujoco)

usvs_add_layer(usvs_render sim/render)
target_link_libraries(usvs_render PUBLIC usvs_arm usvs_sim_core PRIVATE mujoco::mujoco PNG::PNG Threads::Threads)
if(OSMESA_FOUND)
  target_link_libraries(usvs_render PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(usvs_render PUBLIC USVS_HAS_OSMESA=1)
endif()

usvs_add_layer(usvs_scene bench/scene)
target_link_libraries(usvs_scene PUBLIC usvs_imaging usvs_arm usvs_servo_estimation usvs_servo_motion usvs_servo_segmentation usvs_servo_intensity
                      nlohmann_json::nlohmann_json)
usvs_add_layer(usvs_loop bench/loop)
target_link_libraries(usvs_loop PUBLIC usvs_scene)
usvs_add_layer(usvs_env bench/env)
target_link_libraries(usvs_env PUBLIC usvs_loop Threads::Threads)
# Bundled scenes, meshes and suites (bench/scene/bundled_data.cc): $USVS_DATA, else the installed
# share/usvs beside the binary (from bin/ or from the Python module's folder), else the source tree.
file(RELATIVE_PATH usvs_data_from_bindir /p/${CMAKE_INSTALL_BINDIR} /p/${USVS_INSTALL_DATADIR})
file(RELATIVE_PATH usvs_data_from_pythondir /p/${USVS_INSTALL_PYTHONDIR}/usvs /p/${USVS_INSTALL_DATADIR})
set_source_files_properties(${PROJECT_SOURCE_DIR}/bench/scene/bundled_data.cc PROPERTIES
                            COMPILE_DEFINITIONS "USVS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";USVS_DATA_FROM_BINDIR=\"${usvs_data_from_bindir}\";USVS_DATA_FROM_PYTHONDIR=\"${usvs_data_from_pythondir}\"")

usvs_add_layer(usvs_batch bench/batch)
target_link_libraries(usvs_batch PUBLIC usvs_loop Threads::Threads)

usvs_add_layer(usvs_video bench/video)
target_link_libraries(usvs_video PUBLIC usvs_loop usvs_render)

usvs_add_layer(usvs_cli bench/cli)
target_link_libraries(usvs_cli PUBLIC usvs_env)

add_executable(usvs ${PROJECT_SOURCE_DIR}/bench/cli/usvs_main.cc)
target_link_libraries(usvs PRIVATE usvs_cli usvs_batch usvs_video usvs_render CLI11::CLI11)
target_compile_definitions(usvs PRIVATE USVS_VERSION="${PROJECT_VERSION}")

# cmake --install, the CMake package usvs (find_package(usvs CONFIG)) and cpack -G DEB.
include(${PROJECT_SOURCE_DIR}/scripts/cmake/usvs_install.cmake)

# The Python module usvs (bench/python/): pybind11 bindings and the Gymnasium-style Env.
option(USVS_BUILD_PYTHON "Build the Python module usvs (pybind11, bench/python/)" ON)
if(USVS_BUILD_PYTHON)
  add_subdirectory(bench/python)
endif()

if(USVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test executable per role, linking that role's library (and only what its tests reach
  # into besides), labelled by its folder ("sim/imaging"; ctest -L takes a regex: -L sim, -L imaging).
  #   role     folder under tests/   library       extra links
  set(test_roles
    "servo|servo|usvs_servo|"
    "servo_estimation|servo/estimation|usvs_servo_estimation|"
    "servo_motion|servo/motion|usvs_servo_motion|"
    "servo_segmentation|servo/segmentation|usvs_servo_segmentation|"
    "servo_intensity|servo/intensity|usvs_servo_intensity|"
    "core|sim/core|usvs_sim_core|"
    "mesh|sim/mesh|usvs_mesh|"
    "imaging|sim/imaging|usvs_imaging|usvs_servo_segmentation"
    "arm|sim/arm|usvs_arm|mujoco::mujoco"
    "render|sim/render|usvs_render|"
    "scene|bench/scene|usvs_scene|"
    "loop|bench/loop|usvs_loop|"
    "env|bench/env|usvs_env|"
    "batch|bench/batch|usvs_batch|"
    "video|bench/video|usvs_video|"
    "cli|bench/cli|usvs_cli|")
  foreach(entry IN LISTS test_roles)
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 role)
    list(GET parts 1 folder)
    list(GET parts 2 library)
    list(GET parts 3 extra)
    file(GLOB tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${folder}/*_test.cc)
    if(NOT tests)
      continue()
    endif()
    add_executable(${role}_tests ${tests})
    target_link_libraries(${role}_tests PRIVATE ${library} ${extra} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${role}_tests PRIVATE USVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               USVS_BINARY_DIR="${PROJECT_BINARY_DIR}")
    set(test_environment "")
    if(USVS_SANITIZE)
      # Third-party leaks (assimp's OBJ importer, OSMesa's driver state) are suppressed by
      # tests/sanitizer/lsan.supp; every usvs leak still fails the test.
      set(test_environment "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizer/lsan.supp:print_suppressions=0")
    endif()
    if(role STREQUAL "cli")
      # usvs_main_test runs the usvs program itself.
      add_dependencies(cli_tests usvs)
      target_compile_definitions(cli_tests PRIVATE USVS_VERSION_TEXT="${PROJECT_VERSION}")
    endif()
    gtest_discover_tests(${role}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${folder}"
                         ENVIRONMENT "${test_environment}")
  endforeach()

  # The layering check itself: it passes on this tree and fails on a tree that breaks a rule.
  add_test(NAME Layering.ThisTreePasses
           COMMAND ${CMAKE_COMMAND} -DUSVS_ROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
  add_test(NAME Layering.ServoIncludingSimFails
           COMMAND ${CMAKE_COMMAND} -DUSVS_ROOT=${PROJECT_SOURCE_DIR}/tests/layering/servo_includes_sim
                   -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
  set_tests_properties(Layering.ServoIncludingSimFails PROPERTIES WILL_FAIL TRUE)
  add_test(NAME Layering.ThirdPartyInSimHeaderFails
           COMMAND ${CMAKE_COMMAND} -DUSVS_ROOT=${PROJECT_SOURCE_DIR}/tests/layering/mujoco_in_arm_header
                   -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
  set_tests_properties(Layering.ThirdPartyInSimHeaderFails PROPERTIES WILL_FAIL TRUE)
  set_tests_properties(Layering.ThisTreePasses Layering.ServoIncludingSimFails
                       Layering.ThirdPartyInSimHeaderFails PROPERTIES LABELS "layering")

  # The headline figures the docs state, rerun (tests/results/check_results.py, about 1.5 minutes on
  # 2 cores). Not under the sanitizers: B-mode episodes there run ten times slower.
  if(NOT USVS_SANITIZE AND NOT USVS_FUZZ AND EXISTS /usr/bin/python3)
    add_test(NAME Results.DocumentedFigures
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/results/check_results.py ${PROJECT_BINARY_DIR})
    set_tests_properties(Results.DocumentedFigures PROPERTIES LABELS "results" TIMEOUT 600)
  endif()

  # The installed tree, a downstream find_package(usvs CONFIG) project and the Debian package
  # (tests/install/). Not under the sanitizers: the installed libraries would need their flags.
  if(NOT USVS_SANITIZE AND NOT USVS_FUZZ)
    add_test(NAME Install.TreeAndDownstream
             COMMAND ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/install-test)
    add_test(NAME Install.DebianPackage
             COMMAND ${PROJECT_SOURCE_DIR}/tests/install/deb_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_BINARY_DIR}/deb-test)
    set_tests_properties(Install.TreeAndDownstream Install.DebianPackage PROPERTIES LABELS "install" TIMEOUT 600)
  endif()
endif()

if(USVS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(sensing_benchmark ${PROJECT_SOURCE_DIR}/bench/perf/sensing_benchmark.cc)
  target_link_libraries(sensing_benchmark PRIVATE usvs_imaging benchmark::benchmark CGAL::CGAL)
  add_executable(bmode_benchmark ${PROJECT_SOURCE_DIR}/bench/perf/bmode_benchmark.cc)
  target_link_libraries(bmode_benchmark PRIVATE usvs_loop benchmark::benchmark)
  add_executable(episode_benchmark ${PROJECT_SOURCE_DIR}/bench/perf/episode_benchmark.cc)
  target_link_libraries(episode_benchmark PRIVATE usvs_loop benchmark::benchmark mujoco::mujoco)
  # VTK stays optional: vtkPlaneCutter joins the slicing comparison only when it is installed.
  find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel FiltersCore)
  if(VTK_FOUND AND TARGET sensing_benchmark)
    target_link_libraries(sensing_benchmark PRIVATE ${VTK_LIBRARIES})
    target_compile_definitions(sensing_benchmark PRIVATE USVS_HAVE_VTK=1)
  endif()
endif()

if(USVS_FUZZ)
  foreach(name fuzz_mesh_loader fuzz_scene_parser)
    add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/fuzz/${name}.cc)
    target_link_libraries(${name} PRIVATE usvs_loop)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
