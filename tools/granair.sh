#!/usr/bin/env bash
# granair's two commands (README.md):
#   bash tools/granair.sh run [SCENE] [coordinator options...]
#       installs what is missing, builds Release, runs SCENE (default configs/die_filling.yaml)
#       with --out out/<scene name>
#   bash tools/granair.sh test
#       installs what is missing, builds with warnings as errors and runs the whole test suite,
#       then builds with AddressSanitizer + UndefinedBehaviorSanitizer and runs it again,
#       then builds the libFuzzer harnesses (fuzz/) and runs each for a bounded time
# Only Debian 12 packages are used; nothing is downloaded at build time.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake ninja-build g++ pkg-config libzmq3-dev cppzmq-dev libprotobuf-dev
          protobuf-compiler libeigen3-dev libhdf5-dev libyaml-cpp-dev libcli11-dev
          nlohmann-json3-dev libxxhash-dev googletest libgtest-dev libgmock-dev clang-format
          clang libclang-rt-14-dev
          python3-zmq python3-protobuf python3-numpy  # python-dem-node (docs/python-node.md)
          python3-h5py python3-matplotlib  # bench/trade_study.py --quick (a system test)
          libliggghts-dev libopenmpi-dev openmpi-bin)  # liggghts-node, run under mpirun
JOBS=$(nproc 2>/dev/null || echo 2)

install_deps() {
    local missing=()
    for p in "${PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
            missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    echo "granair: installing ${missing[*]}" >&2
    local sudo=()
    [ "$(id -u)" -ne 0 ] && sudo=(sudo)
    export DEBIAN_FRONTEND=noninteractive
    "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}" ||
        { "${sudo[@]}" apt-get update && \
          "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"; }
}

build() {  # build PRESET
    cmake --preset "$1" >/dev/null
    cmake --build --preset "$1" -j "$JOBS"
}

cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
    run)
        install_deps
        build release
        scene=configs/die_filling.yaml
        if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then scene=$1; shift; fi
        name=$(basename "$scene" .yaml)
        exec build/release/bin/coordinator "$scene" --out "out/$name" "$@"
        ;;
    test)
        install_deps
        build ci
        ctest --preset ci -j "$JOBS"
        build asan
        ctest --preset asan -j "$JOBS"
        build fuzz  # libFuzzer harnesses (clang), each run for 60 s (docs/tests.md)
        ctest --preset fuzz -j "$JOBS"
        ;;
    *)
        sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
        [ -z "$cmd" ] || [ "$cmd" = "-h" ] || [ "$cmd" = "--help" ] || exit 2
        ;;
esac
