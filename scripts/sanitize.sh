#!/usr/bin/env bash
# `make sanitize` (CI runs it after `make test`): the whole test suite built with
# AddressSanitizer + UndefinedBehaviorSanitizer (leaks included), and the viewer's threading
# tests (the render worker, its restarts and the 1,000-change stress test) with
# ThreadSanitizer. Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${JOBS:-2}

# A test that compares methods within wall-clock time budgets: a sanitizer's slowdown, not a
# bug, would fail it. It runs in the plain build.
timing_tests='Compare.BlursErrorStopsFallingWhileStratifiedAndFourierConverge'

echo "== AddressSanitizer + UndefinedBehaviorSanitizer: the whole suite"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFDOF_SANITIZE=address,undefined > build-asan.configure.log 2>&1 ||
  { cat build-asan.configure.log; exit 1; }
cmake --build build-asan -j"$jobs"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
(cd build-asan && ctest --output-on-failure -j"$jobs" --timeout 1800 -E "$timing_tests")

echo "== ThreadSanitizer: the viewer's render worker"
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFDOF_SANITIZE=thread -DFDOF_BUILD_VIEWER=OFF > build-tsan.configure.log 2>&1 ||
  { cat build-tsan.configure.log; exit 1; }
cmake --build build-tsan -j"$jobs" --target fdof_tests
# oneTBB's scheduler is not instrumented, so TSan cannot see that a parallel_for's join orders
# its workers' writes before the caller's reads, and reports them (seen: StratifiedRender's
# result read after the pass). ONE_THREAD=1 gives every render a one-thread arena, so the
# threads TSan checks are the viewer's own: the UI thread, the render worker, their hand-offs.
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$(pwd)/scripts/tsan.supp
ONE_THREAD=1 build-tsan/fdof_tests --gtest_filter='RenderSession*:Script*'
echo "sanitizers: no report"
