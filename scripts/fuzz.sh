#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/CMakeLists.txt, clang, ASan + UBSan), makes their seed
# corpora from the shipped and shared scenes, runs each target for SECONDS_PER_TARGET and
# prints, per target, the executions done and the findings. Exits non-zero on any crash,
# leak, timeout, out-of-memory or undefined behaviour.
#
#   scripts/fuzz.sh BUILD_DIR SECONDS_PER_TARGET
#
# BUILD_DIR holds the build, seeds/ (remade each run), corpus/<target>/ (kept between runs,
# so that long runs build on short ones), artifacts/ (the inputs that failed) and
# <target>.log. Nothing is written into the repository. FDOF_SHARED_DIR overrides where the
# shared scenes are (default: ../shared beside the repository); JOBS the build's -j (2).
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 BUILD_DIR SECONDS_PER_TARGET" >&2
  exit 2
fi
BUILD=$1
SECONDS_PER_TARGET=$2
case "$SECONDS_PER_TARGET" in
  '' | *[!0-9]*) echo "fuzz.sh: SECONDS_PER_TARGET must be a whole number of seconds" >&2; exit 2 ;;
esac
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SHARED=${FDOF_SHARED_DIR:-$ROOT/../shared}
JOBS=${JOBS:-2}
TARGETS="fuzz_gltf fuzz_obj fuzz_cli"

mkdir -p "$BUILD"
BUILD=$(cd "$BUILD" && pwd)

if ! cmake -S "$ROOT/fuzz" -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang >"$BUILD/configure.log" 2>&1; then
  cat "$BUILD/configure.log"
  echo "fuzz.sh: configuring the fuzz targets failed" >&2
  exit 1
fi
if ! cmake --build "$BUILD" -j"$JOBS" >"$BUILD/build.log" 2>&1; then
  tail -n 60 "$BUILD/build.log"
  echo "fuzz.sh: building the fuzz targets failed" >&2
  exit 1
fi

rm -rf "$BUILD/seeds"
python3 "$ROOT/fuzz/make_seeds.py" "$ROOT" "$SHARED" "$BUILD/seeds" || { echo "fuzz.sh: making the seeds failed" >&2; exit 1; }
mkdir -p "$BUILD/artifacts"

# Inputs a little longer than the largest seed: room to grow, without the slow giant inputs
# libFuzzer would otherwise try.
max_len_of() {
  local largest
  largest=$(find "$1" -type f -printf '%s\n' | sort -n | tail -n 1)
  echo $(( ${largest:-0} + ${largest:-0} / 4 + 256 ))
}

status=0
summary=""
for target in $TARGETS; do
  case $target in
    fuzz_gltf) seeds=$BUILD/seeds/gltf ;;
    fuzz_obj) seeds=$BUILD/seeds/obj ;;
    fuzz_cli) seeds=$BUILD/seeds/cli ;;
  esac
  corpus=$BUILD/corpus/$target
  mkdir -p "$corpus"
  cp -n "$seeds"/* "$corpus"/ 2>/dev/null
  max_len=$(max_len_of "$seeds")
  log=$BUILD/$target.log
  dict=$ROOT/fuzz/${target#fuzz_}.dict
  dict_arg=()
  [ -f "$dict" ] && dict_arg=(-dict="$dict")
  # Artifacts from an earlier run would be counted again: keep them aside.
  for old in "$BUILD/artifacts/$target"-*; do
    [ -e "$old" ] && mkdir -p "$BUILD/artifacts/old" && mv "$old" "$BUILD/artifacts/old/"
  done
  echo "fuzz.sh: $target for ${SECONDS_PER_TARGET} s (max_len $max_len, corpus $(ls "$corpus" | wc -l) inputs)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$BUILD/$target" -max_total_time="$SECONDS_PER_TARGET" -print_final_stats=1 -max_len="$max_len" \
      -rss_limit_mb=4096 -timeout=30 -detect_leaks=1 -artifact_prefix="$BUILD/artifacts/$target-" \
      "${dict_arg[@]}" "$corpus" >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | tail -n 1 | awk '{print $2}')
  findings=$(ls "$BUILD/artifacts" 2>/dev/null | grep -E "^$target-(crash|leak|timeout|oom)-" || true)
  if [ $rc -ne 0 ] || [ -n "$findings" ]; then
    status=1
    line="$target: ${execs:-?} executions, exit code $rc, FINDINGS: ${findings:-none saved} (log: $log)"
    grep -E "ERROR: |runtime error|SUMMARY" "$log" | head -n 5
  else
    line="$target: ${execs:-?} executions in ${SECONDS_PER_TARGET} s, corpus $(ls "$corpus" | wc -l) inputs, findings: none"
  fi
  echo "$line"
  summary="$summary$line"$'\n'
done

echo "fuzz.sh: summary"
printf '%s' "$summary"
exit $status
