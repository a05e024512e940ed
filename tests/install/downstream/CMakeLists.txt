# A program built against an installed usvs (tests/install/install_test.sh):
#   cmake -S tests/install/downstream -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B
cmake_minimum_required(VERSION 3.22)
project(usvs_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(usvs 0.1 CONFIG REQUIRED)
add_executable(downstream main.cc)
target_link_libraries(downstream PRIVATE usvs::bench)
# The package's data folder (scenes/, meshes/, suites/).
target_compile_definitions(downstream PRIVATE USVS_PACKAGE_DATA_DIR="${usvs_DATA_DIR}")
