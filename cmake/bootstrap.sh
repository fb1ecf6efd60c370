#!/usr/bin/env bash
# One command for a fresh Debian 12 machine (run as root):
#   bash cmake/bootstrap.sh demo   - install what is missing, build, run `imujoint demo`
#   bash cmake/bootstrap.sh test   - install what is missing, build, run every test (ctest)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake g++ make libeigen3-dev doctest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev gnuplot-nox)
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
    ;;
  *)
    echo "usage: bash cmake/bootstrap.sh demo|test" >&2
    exit 2
    ;;
esac
