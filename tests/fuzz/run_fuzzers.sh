#!/bin/bash
# run_fuzzers.sh SOURCE_DIR [SECONDS]: builds fuzz_messages and fuzz_config with clang and
# libFuzzer (AddressSanitizer and UBSan on), then runs each for SECONDS (default 60) from the
# checked-in corpus in tests/fuzz/corpus/. Exits non-zero on any finding, leaving the input
# that found it in $NUNO_FUZZ_BUILD_DIR/findings/ (reproduce: build-fuzz/bin/fuzz_X FILE).
# The build goes to $NUNO_FUZZ_BUILD_DIR (default SOURCE_DIR/build-fuzz).
set -euo pipefail
src=$(cd "$1" && pwd)
seconds=${2:-60}
build=${NUNO_FUZZ_BUILD_DIR:-$src/build-fuzz}
jobs=${NUNO_JOBS:-2}

flags="-O1 -g -fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined"
if ! CC=clang CXX=clang++ cmake -S "$src" -B "$build" -DNUNO_FUZZ=ON -DCMAKE_BUILD_TYPE=Debug \
       -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" > "$build.configure.log" 2>&1; then
  cat "$build.configure.log"; exit 1
fi
cmake --build "$build" -j"$jobs" --target fuzz_messages fuzz_config > "$build.build.log" 2>&1 \
  || { tail -50 "$build.build.log"; exit 1; }

mkdir -p "$build/findings"
status=0
for fuzzer in messages config; do
  work=$(mktemp -d)  # new inputs go here; the checked-in corpus is only read
  echo "fuzz_$fuzzer: ${seconds} s from $(ls "$src/tests/fuzz/corpus/$fuzzer" | wc -l) seeds"
  if ! (cd "$build/findings" && ASAN_OPTIONS=detect_leaks=1 "$build/bin/fuzz_$fuzzer" -max_total_time="$seconds" \
          -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 "$work" "$src/tests/fuzz/corpus/$fuzzer" \
          > "$build/fuzz_$fuzzer.log" 2>&1); then
    echo "fuzz_$fuzzer FOUND A PROBLEM:"; tail -40 "$build/fuzz_$fuzzer.log"; status=1
  else
    grep -E "stat::number_of_executed_runs|cov:" "$build/fuzz_$fuzzer.log" | tail -2
  fi
  rm -rf "$work"
done
exit $status
