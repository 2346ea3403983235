#!/bin/sh
# The MPI tests: tune planner on 1 process and on 2 and 4 ranks gives the same
# JSON byte for byte; a job killed under 2 ranks and resumed under 4 from its
# checkpoint ends with the same result; more ranks than tuning worlds is bad
# input (exit 2), not a hang. Usage: run_mpi_tests.sh BUILD_DIR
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
echo "mpi: 1, 2 and 4 ranks agree; resume under another rank count agrees; too many ranks refused"
