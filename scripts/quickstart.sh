#!/usr/bin/env bash
# One-command set-up on a fresh Debian 12 machine, then the default job or the tests.
#   bash scripts/quickstart.sh benchmark   # install, build, run the default job into results/
#   bash scripts/quickstart.sh test        # install, build, run the whole test suite
# Installs the Debian packages that are missing (as root, or through sudo), configures
# and builds into build/ (override with BUILD_DIR), and installs the Python package into
# /usr/local's dist-packages (cmake --install --component python), so that Debian's
# /usr/bin/python3 imports servobench; it touches nothing else.
set -euo pipefail

mode=${1:-}
case "$mode" in
  benchmark|test) ;;
  *) echo "usage: bash scripts/quickstart.sh benchmark|test" >&2; exit 2 ;;
esac

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${BUILD_DIR:-$root/build}

packages=(
  cmake g++ make
  libmujoco-dev libqhull-dev     # Debian's mujoco CMake config names qhull's headers
  libeigen3-dev libopencv-dev nlohmann-json3-dev libcli11-dev
  libegl-dev libegl-mesa0 libgl1-mesa-dri  # headless EGL; llvmpipe where there is no GPU
  libgtest-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy
  pybind11-dev python3-dev python3-pytest python3-pandas   # import servobench, and its tests
  slurm-wlm munge                # the cluster test: a real single-node Slurm
  chromium                       # the report's test: the page in a real headless browser
  procps util-linux              # pgrep, setsid: the external-controller tests look for leftovers
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "quickstart: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi

jobs=$(nproc)
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo=sudo
$sudo cmake --install "$build" --component python --prefix /usr/local >/dev/null

servobench="$build/bench/servobench"
case "$mode" in
  benchmark)
    # the default sweep (Cervera et al.'s 2D vs 3D across gains and calibration noise),
    # its figures, and every scene's stereo views; each part says how long it took
    job_start=$SECONDS
    part_start=$SECONDS
    took() { echo "quickstart: $1 took $((SECONDS - part_start)) s" >&2; part_start=$SECONDS; }
    "$servobench" sweep --out "$root/results/default"
    "$servobench" figures "$root/results/default/summary.json" --out "$root/results/default/figures"
    took "the default sweep and its figures"
    echo "quickstart: wrote $root/results/default/summary.json and figures/"
    # Pauli et al.: inspection and insertion of both pegs, several starts and head settings
    "$servobench" sweep "$root/results/specs/pauli_peg_in_hole.json" --out "$root/results/pauli"
    took "the Pauli sweep"
    echo "quickstart: wrote $root/results/pauli/summary.json"
    out="$root/results/renders"
    "$servobench" scenes | while read -r scene rig; do
      "$servobench" render --scene "$scene" --rig "$rig" --width 640 --height 480 --depth \
        --out "$out/${scene}_${rig}"
      echo "quickstart: wrote $out/${scene}_${rig}"
    done
    took "the renders"
    echo "quickstart: the default job took $((SECONDS - job_start)) s after the build ($(nproc) cores)"
    ;;
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs"
    ;;
esac
