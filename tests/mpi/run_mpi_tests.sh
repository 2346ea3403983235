#!/bin/sh
# The MPI tests: tune planner, tune controller and verify lyapunov (also
# --certify, with its certificate) on 1 process and on 2 and 4 ranks give the
# same JSON byte for byte; a tuning job killed
# under 2 ranks and resumed under 4 from its checkpoint ends with the same
# result; more ranks than work items (tuning worlds, step directions, chunks of
# samples) is bad input (exit 2), not a hang. Usage: run_mpi_tests.sh BUILD_DIR
set -eu
Q="$(cd "$1" && pwd)/quadtrack"
MPIRUN="mpirun --allow-run-as-root --oversubscribe"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$Q" scenarios generate --count 12 --seed 3 --out "$T/w" > /dev/null
A="tune planner --scenarios $T/w --max-evals 40 --json --min-clearance 0.15"
"$Q" $A > "$T/one.json" 2> /dev/null
for np in 2 4; do
  $MPIRUN -np $np "$Q" $A > "$T/np$np.json" 2> /dev/null
  cmp "$T/one.json" "$T/np$np.json" || { echo "mpi: -np $np differs from one process" >&2; exit 1; }
done
# Killed part-way under 2 ranks, resumed under 4.
timeout -s KILL 3 $MPIRUN -np 2 "$Q" $A --checkpoint "$T/ck" > /dev/null 2>&1 || true
$MPIRUN -np 4 "$Q" $A --checkpoint "$T/ck" > "$T/resumed.json" 2> /dev/null
cmp "$T/one.json" "$T/resumed.json" || { echo "mpi: resumed run differs" >&2; exit 1; }
# 9 tuning worlds (12 with 3 held out): 12 ranks are too many.
set +e
$MPIRUN -np 12 "$Q" $A > /dev/null 2> "$T/err"
code=$?
set -e
[ "$code" -ne 0 ] && grep -q "mpirun -np" "$T/err" || { echo "mpi: too many ranks not refused" >&2; exit 1; }

# Like "$Q $@" under 1, 2 and 4 ranks: the same stdout byte for byte.
same_on_1_2_4() {
  name=$1
  shift
  "$Q" "$@" > "$T/$name.one" 2> /dev/null
  for np in 2 4; do
    $MPIRUN -np $np "$Q" "$@" > "$T/$name.np$np" 2> /dev/null
    cmp "$T/$name.one" "$T/$name.np$np" || { echo "mpi: $name: -np $np differs from one process" >&2; exit 1; }
  done
}
# "$Q $@" under NP ranks: refused (exit 2) with one line naming mpirun -np.
refused_on() {
  np=$1
  shift
  set +e
  $MPIRUN -np "$np" "$Q" "$@" > /dev/null 2> "$T/err"
  code=$?
  set -e
  [ "$code" -eq 2 ] && grep -q "^quadtrack: key 'mpirun -np'" "$T/err" ||
    { echo "mpi: $* under -np $np not refused (exit $code)" >&2; cat "$T/err" >&2; exit 1; }
}

# tune controller: the 8 step directions over the ranks.
C="tune controller --leg tests/data/leg_ok.yaml --max-joint-speed 3 --max-evals 40 --json"
same_on_1_2_4 controller $C
# A job killed after 12 evaluations under 2 ranks (its checkpoint cut to them:
# the journal is written a line per evaluation), resumed under 4.
$MPIRUN -np 2 "$Q" $C --checkpoint "$T/cc" > /dev/null 2> /dev/null
awk '/^x / { if (++n > 12) exit } { print }' "$T/cc" > "$T/cc12" && mv "$T/cc12" "$T/cc"
$MPIRUN -np 4 "$Q" $C --checkpoint "$T/cc" > "$T/cresumed.json" 2> "$T/err"
grep -q "resuming from $T/cc (12 evaluations recorded)" "$T/err" ||
  { echo "mpi: tune controller did not resume from its checkpoint" >&2; exit 1; }
cmp "$T/controller.one" "$T/cresumed.json" || { echo "mpi: resumed tune controller differs" >&2; exit 1; }
refused_on 5 $C --directions 4

# verify lyapunov: chunks of 8192 samples and the optimisation starts over the
# ranks; violated (the paper leg, a clamped counterexample) and holding.
L="verify lyapunov --leg examples/config/paper_leg.yaml --starts 8 --json"
same_on_1_2_4 lyapunov_violated $L --samples 40000
grep -q '"verdict":"violated"' "$T/lyapunov_violated.one" || { echo "mpi: expected a violation" >&2; exit 1; }
same_on_1_2_4 lyapunov_holds $L --samples 40000 --exclude-clamped --sigma-min 0.01
grep -q '"verdict":"holds"' "$T/lyapunov_holds.one" || { echo "mpi: expected decrease to hold" >&2; exit 1; }
refused_on 4 $L --samples 20000

# verify lyapunov --certify: the frontier's subtrees over the ranks, rebalanced
# between rounds. The same JSON (but "time") and the same certificate on 1, 2
# and 4 ranks, certified (a few thousand boxes at dt = 0.05 s; at the leg
# file's 1 ms RK4's cancelling form proves the patch in its six roots), unknown
# on a spent --max-boxes and refuted; the 4-rank certificate re-checks.
V="verify lyapunov --leg tests/data/verify/leg_patch.yaml --certify --sigma-min 0.01 --exclude-clamped --jobs 1 --json"
certify_on_1_2_4() {
  name=$1
  shift
  "$Q" $V "$@" --certificate "$T/$name.one.cert" 2> /dev/null | sed 's/"time":[^,}]*//' > "$T/$name.one"
  for np in 2 4; do
    $MPIRUN -np $np "$Q" $V "$@" --certificate "$T/$name.np$np.cert" 2> /dev/null |
      sed 's/"time":[^,}]*//' > "$T/$name.np$np"
    cmp "$T/$name.one" "$T/$name.np$np" || { echo "mpi: certify $name: -np $np differs from one process" >&2; exit 1; }
    if [ -e "$T/$name.one.cert" ] || [ -e "$T/$name.np$np.cert" ]; then
      cmp "$T/$name.one.cert" "$T/$name.np$np.cert" ||
        { echo "mpi: certify $name: -np $np certificate differs" >&2; exit 1; }
    fi
  done
}
certify_on_1_2_4 certified --dt 0.05
field() { grep -o "\"$1\":[0-9]*" "$2" | head -1 | cut -d: -f2; }
total=$(field total "$T/certified.one")
proved=$(field proved "$T/certified.one")
grep -q '"verdict":"certified"' "$T/certified.one" && [ "$total" -gt 2048 ] ||
  { echo "mpi: certify: expected certified beyond the breadth-first start's 2048 boxes" >&2; cat "$T/certified.one" >&2; exit 1; }
"$Q" verify check-certificate --leg tests/data/verify/leg_patch.yaml --certificate "$T/certified.np4.cert" |
  grep -q "^verify check-certificate: valid: $proved boxes proved" ||
  { echo "mpi: the 4-rank certificate does not re-check" >&2; exit 1; }
# One box short of the tree, and half of it (spent while the pieces handed
# off between the rounds are being searched on other ranks): unknown, the same
# undecided boxes on every rank count.
for budget in $((total - 1)) $((total / 2)); do
  certify_on_1_2_4 budget --dt 0.05 --max-boxes $budget
  grep -q '"verdict":"unknown"' "$T/budget.one" && [ "$(field total "$T/budget.one")" -eq $budget ] ||
    { echo "mpi: certify: expected unknown after $budget boxes" >&2; exit 1; }
  [ ! -e "$T/budget.one.cert" ] && [ ! -e "$T/budget.np4.cert" ] ||
    { echo "mpi: certify: a certificate written for unknown" >&2; exit 1; }
done
certify_on_1_2_4 refuted --dt 0.8
grep -q '"verdict":"refuted"' "$T/refuted.one" || { echo "mpi: certify: expected refuted" >&2; exit 1; }
# --find-max-dt: a dozen certify runs in turn, then the falsifier's, on 2 ranks as on one.
F="$V --find-max-dt --max-boxes 2000 --samples 16384 --starts 4"
"$Q" $F 2> /dev/null | sed 's/"time":[^,}]*//' > "$T/maxdt.one"
$MPIRUN -np 2 "$Q" $F 2> /dev/null | sed 's/"time":[^,}]*//' > "$T/maxdt.np2"
cmp "$T/maxdt.one" "$T/maxdt.np2" || { echo "mpi: certify --find-max-dt: -np 2 differs from one process" >&2; exit 1; }
grep -q '"certified_max_dt":0' "$T/maxdt.one" || { echo "mpi: certify --find-max-dt: no certified dt" >&2; exit 1; }

# tune gait (when built: physics and tune): the 9 tuning worlds' short walks
# over the ranks. The same JSON (but the rank count and the evaluations per
# second) and the same tuned robot file on 1, 2 and 4 ranks, the stride tuned
# too (each gait cuts the walks at its own step length).
if "$Q" tune gait --help > /dev/null 2>&1; then
  G="tune gait --scenarios $T/w --walk-steps 2 --max-evals 4 --robot examples/config/robot.yaml --step-length 0.02:0.04 --json"
  strip() { sed 's/"evaluations_per_second":[^,}]*//; s/"ranks":[0-9]*//; s#"out":"[^"]*"##; s#"out":null##'; }
  "$Q" $G --out "$T/gait.one.yaml" 2> /dev/null | strip > "$T/gait.one"
  for np in 2 4; do
    $MPIRUN -np $np "$Q" $G --out "$T/gait.np$np.yaml" 2> /dev/null | strip > "$T/gait.np$np"
    cmp "$T/gait.one" "$T/gait.np$np" || { echo "mpi: tune gait: -np $np differs from one process" >&2; exit 1; }
    sed 1d "$T/gait.one.yaml" > "$T/a" && sed 1d "$T/gait.np$np.yaml" > "$T/b" && cmp "$T/a" "$T/b" ||
      { echo "mpi: tune gait: -np $np tuned robot file differs" >&2; exit 1; }
  done
  # The cycle search killed part-way under 2 ranks, resumed under 4.
  timeout -s KILL 4 $MPIRUN -np 2 "$Q" $G --checkpoint "$T/gait.ck" > /dev/null 2>&1 || true
  $MPIRUN -np 4 "$Q" $G --checkpoint "$T/gait.ck" 2> /dev/null | strip | sed 's/"replayed":[0-9]*//' > "$T/gait.resumed"
  sed 's/"replayed":[0-9]*//' "$T/gait.one" | cmp - "$T/gait.resumed" ||
    { echo "mpi: tune gait: resumed run differs" >&2; exit 1; }
  refused_on 12 $G
  gait=", tune gait"
fi

echo "mpi: tune planner, tune controller${gait:-}, verify lyapunov and its --certify agree on 1, 2 and 4 ranks; resume under another rank count agrees; too many ranks refused"
