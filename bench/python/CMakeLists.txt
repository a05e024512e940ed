# The Python module usvs: pybind11 bindings of the scenes, slicer, episodes, suites and a
# Gymnasium-style Env (bench/env/servo_env.h). The compiled part, _usvs, goes to
# ${PROJECT_BINARY_DIR}/python/usvs/ next to the pure-Python usvs/__init__.py, so that
#   PYTHONPATH=build/python /usr/bin/python3 -c "import usvs"
# works from the build tree; `cmake --install` puts the package in lib/python3/dist-packages/usvs.
if(USVS_SANITIZE OR USVS_FUZZ)
  # An extension built with ASan/UBSan cannot be loaded into Debian's unsanitized interpreter.
  message(STATUS "usvs Python module: skipped (USVS_SANITIZE or USVS_FUZZ is ON; an instrumented "
                 "extension cannot load into an unsanitized python3)")
  return()
endif()

# Debian's interpreter: a python3 earlier on PATH (pyenv) may lack numpy or the headers.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "usvs Python module: skipped (needs python3-dev and pybind11-dev: "
                 "apt-get install python3-dev pybind11-dev)")
  return()
endif()
message(STATUS "usvs Python module: ${Python_EXECUTABLE} (Python ${Python_VERSION}), pybind11 ${pybind11_VERSION}")

# The static layers end up in a shared module: they need position-independent code.
set_property(TARGET usvs_servo usvs_servo_estimation usvs_servo_motion usvs_servo_segmentation usvs_servo_intensity usvs_mesh usvs_imaging usvs_arm usvs_scene usvs_loop usvs_env usvs_batch
             PROPERTY POSITION_INDEPENDENT_CODE ON)

set(usvs_python_dir ${PROJECT_BINARY_DIR}/python/usvs)
# The module by area: usvs_module.cc (the module, errors), conversions, mesh, scene and env bindings.
file(GLOB usvs_python_bindings CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
pybind11_add_module(usvs_python MODULE ${usvs_python_bindings})
target_link_libraries(usvs_python PRIVATE usvs_batch usvs_env)
add_dependencies(usvs_python check_layering)
set_target_properties(usvs_python PROPERTIES OUTPUT_NAME _usvs
                      LIBRARY_OUTPUT_DIRECTORY ${usvs_python_dir})
target_compile_definitions(usvs_python PRIVATE USVS_VERSION="${PROJECT_VERSION}")

# The pure-Python part, copied at build time so an edit reaches the build tree without reconfiguring.
file(GLOB usvs_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/usvs/*.py)
set(usvs_python_copies "")
foreach(source IN LISTS usvs_python_sources)
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${usvs_python_dir}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${usvs_python_dir}/${name}
                     DEPENDS ${source} VERBATIM)
  list(APPEND usvs_python_copies ${usvs_python_dir}/${name})
endforeach()
add_custom_target(usvs_python_package ALL DEPENDS ${usvs_python_copies})
add_dependencies(usvs_python usvs_python_package)

install(TARGETS usvs_python LIBRARY DESTINATION lib/python3/dist-packages/usvs COMPONENT python)
install(FILES ${usvs_python_sources} DESTINATION lib/python3/dist-packages/usvs COMPONENT python)

if(USVS_BUILD_TESTS)
  enable_testing()
  # The layering check refuses pybind11 outside bench/python/, even where any header is allowed.
  add_test(NAME Layering.PybindOutsidePythonFails
           COMMAND ${CMAKE_COMMAND} -DUSVS_ROOT=${PROJECT_SOURCE_DIR}/tests/layering/pybind_in_cli
                   -P ${PROJECT_SOURCE_DIR}/scripts/check_layering.cmake)
  set_tests_properties(Layering.PybindOutsidePythonFails PROPERTIES WILL_FAIL TRUE LABELS "layering")
  # tests/bench/python/test_*.py, one ctest per file, run by Debian's interpreter on the build tree.
  file(GLOB usvs_python_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/bench/python/test_*.py)
  foreach(test_file IN LISTS usvs_python_tests)
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME python.${test_name}
             COMMAND ${Python_EXECUTABLE} -m unittest -v ${test_name}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/bench/python)
    set_tests_properties(python.${test_name} PROPERTIES LABELS "python"
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;USVS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
