#!/usr/bin/env bash
# Wake-up lateness of the hydrohil real-time loop next to cyclictest's, same settings, one
# invocation. A benchmark, not a test: it prints figures and asserts nothing.
#
#   scripts/lateness.sh                    # 2 kHz, SCHED_FIFO 80, 20000 periods, 2 rounds
#   LOOPS=40000 ROUNDS=3 PRIO=80 scripts/lateness.sh
#   SERVE_ARGS="--set rt.cpu_dma_latency=false" scripts/lateness.sh   # an ablation
#
# Each round runs `cyclictest -m -p PRIO -i PERIOD_US -l LOOPS -h …` (Debian `rt-tests`,
# an empty loop on absolute CLOCK_MONOTONIC deadlines that holds /dev/cpu_dma_latency at
# 0 while it runs) and then `hydrohil serve` on the Figure 9 HIL scenario with the
# in-process PD controller on the loopback board (model step + I/O + controller every
# period), SCHED_FIFO PRIO, mlockall, for LOOPS periods, writing every period's lateness
# (`--lateness-log`). Rounds alternate the two so both see the same machine.
#
# Both are reduced the same way: each sample truncated to whole µs (cyclictest's own
# unit), then mean and p99 (the smallest value with ≥ 99 % of the samples at or below it).
# Printed: per round and pooled, min / mean / p99 / max of both and the ratios
# hydrohil / cyclictest of mean and p99.
#
# Needs: cyclictest (apt-get install rt-tests), python3, root (or rtprio + memlock limits)
# for SCHED_FIFO, mlockall and /dev/cpu_dma_latency.
set -euo pipefail
cd "$(dirname "$0")/.."

PERIOD_US=${PERIOD_US:-500}
LOOPS=${LOOPS:-20000}
PRIO=${PRIO:-80}
ROUNDS=${ROUNDS:-2}
BIN=${HYDROHIL:-target/release/hydrohil}
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"

command -v cyclictest >/dev/null || { echo "cyclictest not found: apt-get install rt-tests" >&2; exit 1; }
if [ ! -x "$BIN" ]; then
  cargo build --release -p hydrohil
fi
period_s=$(python3 -c "print($PERIOD_US * 1e-6)")
duration=$(python3 -c "print($LOOPS * $PERIOD_US * 1e-6)")
echo "lateness: $LOOPS periods of $PERIOD_US µs, SCHED_FIFO $PRIO, $ROUNDS rounds; files in $OUT"

for r in $(seq 1 "$ROUNDS"); do
  cyclictest -m -p "$PRIO" -i "$PERIOD_US" -l "$LOOPS" -h 100000 -q > "$OUT/cyclictest-$r.txt"
  "$BIN" serve scenarios/fig9-hil.toml --out "$OUT/serve-$r" \
    --set 'io.backend="loopback"' --set "solver.step=$period_s" \
    --set "rt.priority=$PRIO" --set rt.mlock=true --duration "$duration" \
    --lateness-log "$OUT/hydrohil-$r.txt" ${SERVE_ARGS:-} > "$OUT/serve-$r.txt" 2> "$OUT/serve-$r.err"
done

python3 - "$OUT" "$ROUNDS" <<'PY'
import sys, math
out, rounds = sys.argv[1], int(sys.argv[2])

def cyclictest(path):
    """Samples (µs) from cyclictest's histogram: rows 'NNNNNN CCCCCC', overflows beyond."""
    counts = {}
    over = 0
    for line in open(path):
        if line.startswith("# Histogram Overflows:"):
            over = int(line.split(":")[1].split()[0])
        if line.startswith("#") or not line.strip():
            continue
        f = line.split()
        if len(f) >= 2 and f[0].isdigit() and int(f[1]) > 0:
            counts[int(f[0])] = counts.get(int(f[0]), 0) + int(f[1])
    return counts, over

def hydrohil(path):
    counts = {}
    for line in open(path):
        us = int(line) // 1000
        counts[us] = counts.get(us, 0) + 1
    return counts, 0

def stats(counts, over):
    n = sum(counts.values()) + over
    keys = sorted(counts)
    mean = sum(k * c for k, c in counts.items()) / max(1, n - over)
    want, acc, p99 = math.ceil(0.99 * n), 0, None
    for k in keys:
        acc += counts[k]
        if acc >= want:
            p99 = k
            break
    return dict(n=n, min=keys[0], mean=mean, p99=p99 if p99 is not None else float("inf"),
                max=keys[-1] if not over else float("inf"), over=over)

def merge(a, b):
    c = dict(a[0])
    for k, v in b[0].items():
        c[k] = c.get(k, 0) + v
    return c, a[1] + b[1]

def show(label, s):
    print("  %-10s n %6d  min %4d µs  mean %7.2f µs  p99 %5s µs  max %6s µs" %
          (label, s["n"], s["min"], s["mean"], s["p99"], s["max"]))

pc = ph = None
for r in range(1, rounds + 1):
    c = cyclictest("%s/cyclictest-%d.txt" % (out, r))
    h = hydrohil("%s/hydrohil-%d.txt" % (out, r))
    pc = c if pc is None else merge(pc, c)
    ph = h if ph is None else merge(ph, h)
    sc, sh = stats(*c), stats(*h)
    print("round %d:" % r)
    show("cyclictest", sc)
    show("hydrohil", sh)
    print("  ratio hydrohil/cyclictest: mean %.2f, p99 %.2f" % (sh["mean"] / sc["mean"], sh["p99"] / sc["p99"]))
sc, sh = stats(*pc), stats(*ph)
print("all rounds:")
show("cyclictest", sc)
show("hydrohil", sh)
print("RATIO hydrohil/cyclictest: mean %.2f, p99 %.2f (target ≤ 1.2)" % (sh["mean"] / sc["mean"], sh["p99"] / sc["p99"]))
PY
grep -h "overruns\|lateness  min" "$OUT"/serve-*.txt | sed 's/^/hydrohil report: /'
