#!/usr/bin/env bash
# One command for a fresh Debian 12 machine (run as root):
#   bash cmake/bootstrap.sh demo   - install what is missing, build, run `imujoint demo`
#   bash cmake/bootstrap.sh test   - install what is missing, build, run every test (ctest), then the
#                                    same tests under ASan + UBSan (preset asan, build-asan/), then
#                                    each libFuzzer target for ~30 s (tests/fuzz/run.sh, build-fuzz/)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake g++ make libeigen3-dev doctest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev gnuplot-nox)
# `test` also needs clang and its runtime libraries (libFuzzer, sanitizers) for the fuzz targets.
if [[ ${1:-} == test ]]; then packages+=(clang libclang-rt-14-dev); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

case "${1:-}" in
  demo)
    shift
    cmake --preset release
    cmake --build --preset release --target imujoint-cli
    ./build/examples/cli/imujoint demo "$@"
    ;;
  test)
    cmake --workflow --preset release
    cmake --workflow --preset asan
    bash tests/fuzz/run.sh 30
    ;;
  *)
    echo "usage: bash cmake/bootstrap.sh demo|test" >&2
    exit 2
    ;;
esac
