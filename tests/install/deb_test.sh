#!/usr/bin/env bash
# ctest Install.DebianPackage (label install): cpack -G DEB from the build folder; the package
# declares its runtime dependencies and holds the program, the data and the CMake package.
#   tests/install/deb_test.sh BUILD_DIR WORK_DIR
set -euo pipefail
build="$1"; work="$2"
fail() { echo "deb_test: $*" >&2; exit 1; }
command -v dpkg-deb > /dev/null || { echo "deb_test: dpkg-deb not found (not Debian?): skipped"; exit 0; }

rm -rf "$work"
mkdir -p "$work"
cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work" > "$work/cpack.log" || { cat "$work/cpack.log"; fail "cpack"; }
deb="$(ls "$work"/usvs_*.deb)"
dpkg-deb -I "$deb" | tee "$work/info.txt"
depends="$(sed -n 's/^ Depends: //p' "$work/info.txt")"
for p in libassimp5 libmujoco2.2.2 libosmesa6 libpng16-16 libstdc++6 libc6; do
  [[ ", $depends," == *", $p"[\ ,]* ]] || fail "Depends does not list $p: $depends"
done
# Every shared library the program needs comes from a declared package.
for lib in $(readelf -d "$build/usvs" | sed -n 's/.*Shared library: \[\(.*\)\]/\1/p'); do
  # (awk reads to the end: an early exit would SIGPIPE ldconfig and fail the pipeline)
  path="$(ldconfig -p | awk -v l="$lib" '$1 == l && /x86-64/ && !found {print $NF; found = 1}')"
  [ -n "$path" ] || continue
  pkg="$(dpkg -S "$(readlink -f "$path")" 2>/dev/null || dpkg -S "$path" 2>/dev/null || true)"
  pkg="${pkg%%:*}"
  [ -z "$pkg" ] || [[ ", $depends," == *", $pkg"[\ ,]* ]] || fail "$lib comes from $pkg, not in Depends: $depends"
done
dpkg-deb -c "$deb" > "$work/contents.txt"
for f in ./usr/bin/usvs ./usr/share/usvs/scenes/asymmetric.json ./usr/share/usvs/meshes/kidney.stl \
         ./usr/share/usvs/suites/domain.json ./usr/lib/cmake/usvs/usvsConfig.cmake ./usr/include/usvs/sim/imaging/slicer.h; do
  grep -q " $f\$" "$work/contents.txt" || fail "the package lacks $f"
done
echo "deb_test: $deb declares its dependencies and holds the program, data and CMake package"
