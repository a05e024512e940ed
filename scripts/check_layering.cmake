# The layering of usvs, checked on every build: which project folders and which third-party
# headers each role may include. A violation fails the build with one line per offending include.
#
#   cmake -DUSVS_ROOT=<tree> -P scripts/check_layering.cmake
#
# Rules (a role may always include its own folder, the C++ standard library and Eigen; every role
# but servo also POSIX):
#   servo/            pure math: Eigen only, nothing from sim/ or bench/, no POSIX headers (its
#                     subfolders servo/estimation/, motion/, segmentation/ and intensity/ under the
#                     same rule)
#   sim/core/         what every adapter shares (the input error): the standard library only
#   sim/mesh/         servo, sim/core; CGAL and assimp in .cc files only
#   sim/imaging/      servo, sim/core, sim/mesh
#   sim/arm/          servo, sim/core, sim/mesh; MuJoCo in .cc files only
#   sim/render/       servo, sim/core, sim/mesh, sim/arm; MuJoCo, OSMesa, libpng in .cc files only
#   bench/scene/      servo, sim/{core,mesh,imaging,arm}; nlohmann-json
#   bench/loop/       as scene, plus bench/scene
#   bench/env/        as loop, plus bench/loop
#   bench/batch/      as loop, plus bench/loop
#   bench/video/      as loop, plus sim/render and bench/loop
#   bench/cli/        anything in the project (the usvs program), CLI11
#   bench/perf/       anything (benchmark programs compare against third-party code)
#   bench/python/     as batch, plus bench/env and bench/batch; pybind11 and Python.h (the module usvs)
#   tests/            not checked (a test reaches into whatever it tests)
# Third-party headers not named in a role's list are refused, so a MuJoCo or CGAL type cannot leak
# into the loop, and no adapter's header can pass one on to its users. pybind11 and Python.h are
# refused everywhere but bench/python/, even in the roles that may include any third-party header.
cmake_minimum_required(VERSION 3.22)
if(NOT USVS_ROOT)
  message(FATAL_ERROR "check_layering: pass -DUSVS_ROOT=<source tree>")
endif()

set(scene_deps "servo/ sim/core/ sim/mesh/ sim/imaging/ sim/arm/")
set(loop_deps "${scene_deps} bench/scene/")
set(rules
  "servo|servo/|"
  "sim/core|sim/core/|"
  "sim/mesh|servo/ sim/core/ sim/mesh/|CGAL/ assimp/"
  "sim/imaging|servo/ sim/core/ sim/mesh/ sim/imaging/|"
  "sim/arm|servo/ sim/core/ sim/mesh/ sim/arm/|mujoco/"
  "sim/render|servo/ sim/core/ sim/mesh/ sim/arm/ sim/render/|mujoco/ GL/ png.h"
  "bench/scene|${scene_deps} bench/scene/|nlohmann/"
  "bench/loop|${loop_deps} bench/loop/|nlohmann/"
  "bench/env|${loop_deps} bench/loop/ bench/env/|nlohmann/"
  "bench/batch|${loop_deps} bench/loop/ bench/batch/|nlohmann/"
  "bench/video|${loop_deps} sim/render/ bench/loop/ bench/video/|nlohmann/"
  "bench/cli|*|*"
  "bench/perf|*|*"
  "bench/python|${loop_deps} bench/loop/ bench/env/ bench/batch/ bench/python/|pybind11/ Python.h nlohmann/")

# Every role builds on servo's Eigen types; every role but servo may call POSIX (processes, files).
set(eigen_headers "Eigen/" "unsupported/Eigen/")
set(posix_headers "unistd.h" "fcntl.h" "malloc.h" "pthread.h" "signal.h" "dlfcn.h" "link.h" "sys/")

set(violations "")
foreach(rule IN LISTS rules)
  string(REPLACE "|" ";" parts "${rule}")
  list(GET parts 0 folder)
  list(GET parts 1 allowed_project)
  list(GET parts 2 allowed_third_party)
  separate_arguments(allowed_project)
  separate_arguments(allowed_third_party)
  file(GLOB_RECURSE files "${USVS_ROOT}/${folder}/*.h" "${USVS_ROOT}/${folder}/*.cc")
  foreach(file IN LISTS files)
    # A nested role folder (sim/mesh inside sim) is checked by its own rule only.
    file(RELATIVE_PATH relative "${USVS_ROOT}" "${file}")
    file(STRINGS "${file}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
    get_filename_component(extension "${file}" EXT)
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*([<\"])([^>\"]*)[>\"].*$" "\\1;\\2" parsed "${line}")
      list(GET parsed 0 delimiter)
      list(GET parsed 1 target)
      set(ok FALSE)
      if(delimiter STREQUAL "\"")
        if(allowed_project STREQUAL "*")
          set(ok TRUE)
        else()
          foreach(prefix IN LISTS allowed_project)
            string(FIND "${target}" "${prefix}" at)
            if(at EQUAL 0)
              set(ok TRUE)
            endif()
          endforeach()
        endif()
        if(NOT ok)
          string(JOIN " " named ${allowed_project})
          list(APPEND violations "${relative}: #include \"${target}\": ${folder}/ may include only ${named}")
        endif()
      else()
        # The Python bindings stay in their folder: no other role may need an interpreter.
        if(target MATCHES "^(pybind11/|Python\\.h$)" AND NOT folder STREQUAL "bench/python")
          list(APPEND violations "${relative}: #include <${target}>: pybind11 and Python.h belong in bench/python/ only")
          continue()
        endif()
        # The standard library: no slash and no extension (<vector>, <cmath>).
        if(allowed_third_party STREQUAL "*" OR target MATCHES "^[a-z_]+$")
          set(ok TRUE)
        else()
          set(prefixes ${allowed_third_party} ${eigen_headers})
          if(NOT folder STREQUAL "servo")
            list(APPEND prefixes ${posix_headers})
          endif()
          foreach(prefix IN LISTS prefixes)
            string(FIND "${target}" "${prefix}" at)
            if(at EQUAL 0)
              set(ok TRUE)
            endif()
          endforeach()
          # An adapter's third-party library stops at its .cc: its header shows only usvs types.
          if(ok AND extension STREQUAL ".h" AND folder MATCHES "^sim/" AND NOT target MATCHES "^(unsupported/)?Eigen/")
            set(ok FALSE)
            list(APPEND violations "${relative}: #include <${target}>: a sim/ header must not expose a third-party type; include it in the .cc")
            continue()
          endif()
        endif()
        if(NOT ok)
          string(JOIN " " named ${allowed_third_party} ${eigen_headers})
          list(APPEND violations "${relative}: #include <${target}>: ${folder}/ may include the standard library and ${named}")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

# A source file outside every role folder (e.g. a new sim/foo.cc) has no layer: refuse it too.
file(GLOB loose "${USVS_ROOT}/sim/*.h" "${USVS_ROOT}/sim/*.cc" "${USVS_ROOT}/bench/*.h" "${USVS_ROOT}/bench/*.cc")
foreach(file IN LISTS loose)
  file(RELATIVE_PATH relative "${USVS_ROOT}" "${file}")
  list(APPEND violations "${relative}: a source outside the role folders (sim/{core,mesh,imaging,arm,render}, bench/{scene,loop,env,batch,video,cli,perf,python})")
endforeach()

if(violations)
  list(LENGTH violations count)
  string(REPLACE ";" "\n  " listed "${violations}")
  message(FATAL_ERROR "check_layering: ${count} include(s) break the layering:\n  ${listed}")
endif()
