#!/usr/bin/env bash
# ctest Install.TreeAndDownstream (label install): installs the build into a fresh prefix, moves the
# prefix elsewhere (the install is relocatable: nothing points back into the source or build
# tree), runs the installed usvs from another folder and checks that it reads its data from the
# prefix, then configures, builds and runs tests/install/downstream against the prefix with
# find_package(usvs CONFIG).
#   tests/install/install_test.sh BUILD_DIR WORK_DIR
set -euo pipefail
build="$1"; work="$2"
source_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
fail() { echo "install_test: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work/cwd"
cmake --install "$build" --prefix "$work/staged" > "$work/install.log"
mv "$work/staged" "$work/prefix"
prefix="$work/prefix"
data="$prefix/share/usvs"
for f in bin/usvs share/usvs/scenes/asymmetric.json share/usvs/scenes/arm.xml share/usvs/meshes/kidney.stl \
         share/usvs/suites/domain.json share/usvs/scripts/slurm_bench.sh share/usvs/scripts/parallel_bench.sh \
         include/usvs/sim/imaging/slicer.h include/usvs/servo/moments.h include/usvs/bench/scene/scene.h \
         lib/cmake/usvs/usvsConfig.cmake lib/cmake/usvs/usvsTargets.cmake; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
# Nothing installed names the source tree (the data is found from the binary's location).
if grep -rlI "$source_dir" "$prefix" > "$work/grep.log"; then
  fail "installed files name the source tree: $(tr '\n' ' ' < "$work/grep.log")"
fi

cd "$work/cwd"
env -u USVS_DATA "$prefix/bin/usvs" --version | tee "$work/version.txt"
grep -qx "data: $data" "$work/version.txt" || fail "usvs --version does not report $data"
env -u USVS_DATA "$prefix/bin/usvs" list > "$work/list.txt"
grep -q " $data/meshes/kidney.stl\$" "$work/list.txt" || fail "usvs list does not list $data/meshes/kidney.stl"
# Through PATH (dladdr names the program by its bare argv[0] then).
on_path="$(export PATH="$prefix/bin:$PATH"; env -u USVS_DATA usvs --version)"
grep -qx "data: $data" <<< "$on_path" || fail "usvs found on PATH does not report $data: $on_path"
env -u USVS_DATA "$prefix/bin/usvs" run asymmetric --out "$work/cwd/run" > "$work/run.log"
python3 - "$work/cwd/run/summary.json" "$data" <<'PY' || fail "the installed run did not use the installed scene"
import json, sys
summary, data = json.load(open(sys.argv[1])), sys.argv[2]
text = json.dumps(summary["config"])  # the resolved scene
assert data + "/meshes/kidney.stl" in text and data + "/scenes/arm.xml" in text, text[:400]
assert summary["outcome"] == "recovered", summary["outcome"]
PY
# A bad USVS_DATA: one line, exit 2.
status=0
USVS_DATA="$work/nowhere" "$prefix/bin/usvs" list > /dev/null 2> "$work/bad.txt" || status=$?
[ "$status" = 2 ] || fail "a bad USVS_DATA gave exit $status, expected 2"
grep -q "USVS_DATA = \"$work/nowhere\"" "$work/bad.txt" || fail "a bad USVS_DATA: $(cat "$work/bad.txt")"
[ "$(wc -l < "$work/bad.txt")" = 1 ] || fail "a bad USVS_DATA printed more than one line"

# The downstream project: find_package(usvs CONFIG), usvs::bench; USVS_DATA leads its lookup to
# the prefix (it is not installed beside the data).
cmake -S "$source_dir/tests/install/downstream" -B "$work/downstream" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/downstream-configure.log" || { cat "$work/downstream-configure.log"; fail "configure"; }
cmake --build "$work/downstream" -j2 > "$work/downstream-build.log" || { cat "$work/downstream-build.log"; fail "build"; }
USVS_DATA="$data" "$work/downstream/downstream" | tee "$work/downstream.txt" || fail "the downstream program failed"
grep -qx "data $data (package: $data)" "$work/downstream.txt" || fail "downstream: wrong data folder"
"$prefix/bin/usvs" slice --mesh "$data/meshes/kidney.stl" --pose "0 0 0 0 0 0" > "$work/slice.json"
python3 - "$work/slice.json" "$work/downstream.txt" <<'PY' || fail "downstream: the area differs from usvs slice"
import json, sys
expected = json.load(open(sys.argv[1]))["area"]
line = next(l for l in open(sys.argv[2]) if l.startswith("area "))
area = float(line.split()[1])
assert abs(area - expected) <= 1e-12 * abs(expected), (area, expected)
PY
echo "install_test: the installed tree and the downstream project work"
