#!/usr/bin/env bash
# The installed package: `cmake --install` into a temporary prefix, the out-of-tree
# example controller (examples/cpp_controller) built against it with find_package, then
# run by the installed executable through --plugin in a short sweep: its law with
# angle_weight 1 must give exactly blob2d's episode, and a lower weight another.
#   bash tests/install/install_test.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
build=$(realpath "$1")
work=$(realpath -m "$2")
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
fail() { echo "install_test: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for f in bin/servobench lib/cmake/servobench/servobenchConfig.cmake share/servobench/models \
         include/servobench/harness/plugin.h include/servobench/controllers/blob2d.h; do
  [[ -e "$work/prefix/$f" ]] || fail "not installed: $f"
done
cmake -S "$root/examples/cpp_controller" -B "$work/example" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/example.log" ||
  fail "find_package(servobench) failed: $(tail -3 "$work/example.log")"
cmake --build "$work/example" >> "$work/example.log" || fail "the example did not build: $(tail -3 "$work/example.log")"

cat > "$work/spec.json" <<'JSON'
{"format": 1, "name": "installed",
 "controllers": [{"name": "weighted_blob2d", "gains": [0.2], "angle_weight": [1, 0.5]}, {"name": "blob2d", "gains": [0.2]}],
 "calibration": ["exact"], "start": {"poses": [{"rotation_deg": 15}]},
 "episode": {"timeout_s": 10, "perception": "ideal"}}
JSON
# from another folder, so that nothing of the source tree is found by accident
(cd "$work" && SERVOBENCH_MODELS= "$work/prefix/bin/servobench" sweep spec.json --out out --quiet \
   --plugin "$work/example/libweighted_blob2d.so") || fail "the installed servobench did not run the plug-in"
/usr/bin/python3 - "$work/out/summary.json" <<'PY' || fail "the plug-in's episodes are not what they should be"
import json, sys
episodes = {e["group"]: e for e in json.load(open(sys.argv[1]))["episodes"]}
same = episodes["weighted_blob2d gains=0.2 calibration=exact"]
half = episodes["weighted_blob2d[angle_weight=0.5] gains=0.2 calibration=exact"]
builtin = episodes["blob2d gains=0.2 calibration=exact"]
assert same["metrics"] == builtin["metrics"] and same["reason"] == builtin["reason"], (same, builtin)
assert half["metrics"] != builtin["metrics"], half
PY
# the Python package, where a build with pybind11 installed it: it runs from the prefix
# and finds the prefix's models
package=$(ls -d "$work"/prefix/lib/python3.*/dist-packages 2>/dev/null | head -1 || true)
if [[ -n "$package" && -d "$package/servobench" ]]; then
  (cd "$work" && SERVOBENCH_MODELS= PYTHONPATH="$package" /usr/bin/python3 - "$work/prefix" <<'PY') ||
import os, sys
os.environ.pop("SERVOBENCH_MODELS")
import servobench
assert servobench.__file__.startswith(sys.argv[1]), servobench.__file__
assert os.environ["SERVOBENCH_MODELS"] == os.path.join(sys.argv[1], "share", "servobench", "models")
record = servobench.run({"scenario": "free_camera", "episode": {"perception": "ideal"}})
assert record["metrics"]["reason"] == "converged", record["metrics"]
PY
    fail "the installed Python package did not run an episode from the prefix"
fi
echo "install_test: installed, the example built with find_package(servobench), its law ran as blob2d at weight 1"
