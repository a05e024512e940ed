cmake_minimum_required(VERSION 3.22)
project(usvs VERSION 0.1.0 LANGUAGES CXX)

# usvs: 2-D ultrasound probe visual servoing with image moments (Mebarki, Krupa, Chaumette 2010).
# Modules: servo/ (pure Eigen math) <- sim/ (MuJoCo, CGAL, assimp, OSMesa adapters) <- bench/ (episodes,
# batches, CLI). Each module is one static library; tests/ has one executable per module.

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
find_package(CGAL REQUIRED)
find_package(assimp CONFIG REQUIRED)
find_package(mujoco CONFIG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)

# GCC 12 raises false -Wmaybe-uninitialized and -Wrestrict inside Eigen and libstdc++ headers.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized -Wno-restrict)

# --- servo: pure math on Eigen (nothing from MuJoCo, CGAL, assimp or files) ---
file(GLOB USVS_SERVO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/servo/*.cc)
add_library(usvs_servo STATIC ${USVS_SERVO_SOURCES})
target_include_directories(usvs_servo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usvs_servo PUBLIC Eigen3::Eigen)

# --- sim: the world; third-party types stop at each adapter's edge ---
file(GLOB USVS_SIM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/sim/*.cc)
add_library(usvs_sim STATIC ${USVS_SIM_SOURCES})
target_link_libraries(usvs_sim PUBLIC usvs_servo PRIVATE CGAL::CGAL assimp::assimp mujoco::mujoco nlohmann_json::nlohmann_json PNG::PNG)
if(OSMESA_FOUND)
  target_link_libraries(usvs_sim PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(usvs_sim PUBLIC USVS_HAS_OSMESA=1)
endif()
target_compile_definitions(usvs_sim PUBLIC USVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --- bench: scenarios, episodes, batches, metrics, reports ---
file(GLOB USVS_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cc)
list(FILTER USVS_BENCH_SOURCES EXCLUDE REGEX ".*/(usvs_main|.*_benchmark)\\.cc$")
add_library(usvs_bench STATIC ${USVS_BENCH_SOURCES})
target_link_libraries(usvs_bench PUBLIC usvs_sim nlohmann_json::nlohmann_json Threads::Threads PRIVATE mujoco::mujoco)

add_executable(usvs ${PROJECT_SOURCE_DIR}/bench/usvs_main.cc)
target_link_libraries(usvs PRIVATE usvs_bench CLI11::CLI11)

if(USVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  foreach(module servo sim bench)
    file(GLOB tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${module}/*_test.cc)
    if(tests)
      add_executable(${module}_tests ${tests})
      target_link_libraries(${module}_tests PRIVATE usvs_bench GTest::gtest GTest::gtest_main CGAL::CGAL mujoco::mujoco)
      target_compile_definitions(${module}_tests PRIVATE USVS_BINARY_DIR="${PROJECT_BINARY_DIR}")
      set(test_environment "")
      if(USVS_SANITIZE)
        # Third-party leaks (assimp's OBJ importer, OSMesa's driver state) are suppressed by
        # tests/sanitizer/lsan.supp; every usvs leak still fails the test.
        set(test_environment "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizer/lsan.supp:print_suppressions=0")
      endif()
      gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module} ENVIRONMENT "${test_environment}")
    endif()
  endforeach()
endif()

if(USVS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB benches CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*_benchmark.cc)
  foreach(src ${benches})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE usvs_bench benchmark::benchmark CGAL::CGAL mujoco::mujoco)
  endforeach()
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
    target_link_libraries(${name} PRIVATE usvs_bench)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
