#!/usr/bin/env bash
# Issues 19 and 27: the whole suite N times in a row on a clean clone of HEAD, beside BURNERS CPU
# burners at nice 10 (default: one per core).  Run 1 is the CI entry point (`.ci/run`: install, tests,
# portable tests, lint), runs 2..N `make test`;
# after each run `git status --porcelain` must be empty.  Writes only to a temporary folder.
# CORETYPES: one OpenBLAS core type per run, space-separated ("-": the CPU's own), e.g.
# "- Haswell Prescott - -" for issue 27's `OPENBLAS_CORETYPE=... make test` beside the burners.
#
#   [BURNERS=nproc] [CORETYPES=...] bench/repeat_suite.sh [RUNS=10] [LOG=/tmp/repeat_suite.log]
#
# Prints one line per run (rc, seconds, pytest summary) to the log and stdout; exits 0 only if
# every run passed and left the clone clean.
set -u
RUNS=${1:-10}
LOG=${2:-/tmp/repeat_suite.log}
SRC=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
WORK=$(mktemp -d /tmp/repeat_suite.XXXXXX)
git clone -q "$SRC" "$WORK/clone"
cd "$WORK/clone" || exit 2
BURNERS=${BURNERS:-$(nproc)}
BUSY=""
for _ in $(seq 1 "$BURNERS"); do
  nice -n 10 python3 -c "while True: pass" &          # a CPU-busy neighbour
  BUSY="$BUSY $!"
done
trap 'kill $BUSY 2>/dev/null' EXIT
echo "commit $(git rev-parse --short HEAD), $RUNS runs beside $BURNERS nice-10 burners, start $(date -u +%FT%TZ)" | tee "$LOG"
read -r -a TYPES <<< "${CORETYPES:-}"
failed=0
for i in $(seq 1 "$RUNS"); do
  start=$(date +%s)
  core=${TYPES[$((i - 1))]:--}
  if [ "$core" = - ]; then unset OPENBLAS_CORETYPE; else export OPENBLAS_CORETYPE=$core; fi
  if [ "$i" = 1 ]; then CI=true bash .ci/run > "$WORK/run_$i.log" 2>&1; else CI=true make test > "$WORK/run_$i.log" 2>&1; fi
  rc=$?
  dirty=$(git status --porcelain | wc -l)
  summary=$(grep -E '[0-9]+ (passed|failed)' "$WORK/run_$i.log" | tail -1)
  echo "run $i (OpenBLAS core type ${OPENBLAS_CORETYPE:-own}) rc=$rc $(( $(date +%s) - start )) s, dirty files $dirty: $summary" | tee -a "$LOG"
  if [ "$rc" != 0 ] || [ "$dirty" != 0 ]; then
    failed=$((failed + 1))
    grep -E '^(FAILED|ERROR)' "$WORK/run_$i.log" | tee -a "$LOG"
    git status --porcelain | tee -a "$LOG"
  fi
done
echo "done $(date -u +%FT%TZ): $((RUNS - failed)) of $RUNS runs passed and clean; logs in $WORK" | tee -a "$LOG"
[ "$failed" = 0 ]
