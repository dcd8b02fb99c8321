#!/usr/bin/env bash
# The README's test command while busy loops burn every core (issue 12: a suite that passes
# on a quiet machine and fails on a busy one is broken). Runs it RUNS times (default 3) and
# reports each run's result; exits non-zero if any run failed.
#   scripts/test-under-load.sh [RUNS] [-- extra cargo test args]
set -uo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
shift $(( $# > 0 ? 1 : 0 ))
[ "${1:-}" = "--" ] && shift
# build first, unloaded: the burn is for the tests, not for the compiler
cargo test --workspace --no-run "$@" >/dev/null 2>&1 || { echo "build failed"; exit 2; }
burners=()
for _ in $(seq "$(nproc)"); do
    ( while :; do :; done ) &
    burners+=($!)
done
trap 'kill "${burners[@]}" 2>/dev/null' EXIT
failed=0
for i in $(seq "$runs"); do
    start=$SECONDS
    if cargo test --workspace "$@" >"target/under-load-$i.log" 2>&1; then
        verdict=green
    else
        verdict=FAILED
        failed=1
    fi
    passed=$(grep -o '[0-9]* passed' "target/under-load-$i.log" | awk '{s+=$1} END {print s+0}')
    fails=$(grep -o '[0-9]* failed' "target/under-load-$i.log" | awk '{s+=$1} END {print s+0}')
    echo "under load ($(nproc) busy loops), run $i: $verdict — $passed passed, $fails failed, $((SECONDS - start)) s (log: target/under-load-$i.log)"
done
exit $failed
