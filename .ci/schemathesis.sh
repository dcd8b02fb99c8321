#!/usr/bin/env bash
# Schemathesis (API fuzzer) against a live `hydrohil serve --api` target (issues 9, 11):
# the spec the target serves (GET /api/openapi.yaml), the token from its runtime file, the
# loopback board (the in-process PD: nothing external to wait for; each start runs 2 s).
# Bounded: --max-time for the fuzzer, `timeout` around it. Prints one pass/fail line.
# Usage: .ci/schemathesis.sh [HYDROHIL_BINARY]   (default target/debug/hydrohil)
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-target/debug/hydrohil}
work=$(mktemp -d)
export HYDROHIL_RUNTIME_DIR=$work/rt
"$B" serve scenarios/fig9-hil.toml --set io.backend=loopback --duration 2 \
    --api 127.0.0.1:0 --data-dir "$work/recordings" 2>"$work/serve.log" &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 1 600); do
    grep -q '^api: listening on ' "$work/serve.log" && break
    kill -0 "$pid" 2>/dev/null || { cat "$work/serve.log"; echo "schemathesis: 0 passed, 1 failed (the target did not start)"; exit 1; }
    sleep 0.1
done
url=$(sed -n 's/^api: listening on //p' "$work/serve.log")
port=${url##*:}
token=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["token"])' "$HYDROHIL_RUNTIME_DIR/target-$port.json")
# pip may put the script beside the interpreter rather than on PATH.
ST=$(command -v schemathesis || python3 -c 'import os, sys; print(os.path.join(os.path.dirname(sys.executable), "schemathesis"))')
set +e
timeout 240 "$ST" run "$url/api/openapi.yaml" \
    --header "Authorization: Bearer $token" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance,response_headers_conformance \
    --max-examples "${SCHEMATHESIS_EXAMPLES:-40}" --max-time 90 --workers 1 \
    --request-timeout 10 --seed 1 --no-color 2>&1 | tee "$work/st.log"
rc=${PIPESTATUS[0]}
set -e
# The summary's "Test cases:" line: "N generated, N passed[, N failed]…".
line=$(grep -A1 '^Test cases:' "$work/st.log" | tail -1 || true)
gen=$(grep -oE '[0-9]+ generated' <<<"$line" | grep -oE '[0-9]+' || echo 0)
failed=$(grep -oE '[0-9]+ failed' <<<"$line" | grep -oE '[0-9]+' || echo 0)
if [ "$rc" -eq 0 ] && [ "$failed" -eq 0 ] && [ "$gen" -gt 0 ]; then
    echo "schemathesis: $((gen - failed)) passed, 0 failed (test cases, every operation of docs/api.yaml)"
else
    echo "schemathesis: $((gen - failed)) passed, $((failed > 0 ? failed : 1)) failed (exit $rc)"
    exit 1
fi
