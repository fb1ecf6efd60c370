#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs each for a bounded
# time from its seed corpus; fails on any crash, leak, timeout, out-of-memory or
# undefined behaviour. The seeds in corpus/<target>/ are not modified: the grown
# corpus and any crash input go to build-fuzz/. A crash input belongs, once fixed,
# in corpus/<target>/ (replayed by tests/test_fuzz_corpus.cpp) and in a unit test.
#   bash tests/fuzz/run.sh [seconds per target, default 30]
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-30}
build=build-fuzz
cmake -S tests/fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" -j2 >/dev/null
status=0
for exe in "$build"/fuzz_*; do
  [[ -x $exe && -f $exe ]] || continue
  name=$(basename "$exe")
  target=${name#fuzz_}
  work="$build/corpus/$target"
  mkdir -p "$work" "$build/artifacts/$target"
  if "$exe" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
       -artifact_prefix="$build/artifacts/$target/" "$work" "tests/fuzz/corpus/$target" >"$build/$name.log" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$name.log" | grep -o '[0-9]*$' || echo '?')
    echo "fuzz: $target ok ($runs runs in ${seconds} s, corpus $(ls "$work" | wc -l) inputs)"
  else
    status=1
    echo "fuzz: $target FAILED (log $build/$name.log, inputs in $build/artifacts/$target/)"
    tail -n 40 "$build/$name.log"
  fi
done
exit $status
