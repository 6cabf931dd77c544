#!/usr/bin/env bash
# bench_smoke.tradeoff_*: a tradeoff study stopped (CASE=resume: the --stop-after-runs hook;
# CASE=sigint: a real SIGINT during the reference run) and resumed gives the accuracy columns
# of an uninterrupted study.   tradeoff_resume.sh CASE TRADEOFF WORK_DIR
set -u
case_=$1 exe=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
fail() { echo "bench_smoke.tradeoff_$case_: $*" >&2; exit 1; }
# expect STATUS TEXT LOG CMD...: runs CMD into LOG, checks the exit status and a text of the log.
expect() {
  local want=$1 text=$2 log=$3
  shift 3
  "$@" > "$log" 2>&1
  local rc=$?
  [[ $rc -eq $want ]] || fail "$* : exit $rc, expected $want: $(cat "$log")"
  [[ -z $text ]] || grep -qF -- "$text" "$log" || fail "$* : no '$text' in: $(cat "$log")"
}
# The columns of tradeoff.csv without the wall time (column 12).
timeless() { cut -d, -f1-11,13- "$1"; }
incomplete() {
  grep -q '"complete": false' "$1/tradeoff.json" || fail "$1/tradeoff.json is not marked incomplete"
}
rows() { [[ $(($(wc -l < "$1/tradeoff.csv") - 1)) -eq $2 ]] || fail "$1/tradeoff.csv: not $2 rows: $(cat "$1/tradeoff.csv")"; }

if [[ $case_ == resume ]]; then
  args=(-n 60 --seed 1 --quick --reference-rate 5 --reference-safety 0.5)
  expect 0 "" full.log "$exe" "${args[@]}" --out full
  rows full 3
  grep -q '"complete": true' full/tradeoff.json || fail "full/tradeoff.json is not marked complete"
  expect 3 "stopped after 1 new runs (--stop-after-runs)" p1.log "$exe" "${args[@]}" --out part --stop-after-runs 1
  incomplete part
  rows part 1
  [[ $(wc -l < part/sweep_runs.jsonl) -eq 1 ]] || fail "not one run in the registry after --stop-after-runs 1"
  expect 4 "--seed: this run gives '2'" seed.log "$exe" -n 60 --seed 2 --quick --reference-rate 5 --reference-safety 0.5 --out part --resume
  expect 2 "--resume continues it" again.log "$exe" "${args[@]}" --out part
  expect 3 "2 runs are finished" p2.log "$exe" "${args[@]}" --out part --resume --stop-after-runs 1
  incomplete part
  rows part 2
  expect 0 "2 runs finished before" p3.log "$exe" "${args[@]}" --out part --resume
  grep -q '"complete": true' part/tradeoff.json || fail "part/tradeoff.json is not marked complete"
else
  args=(-n 60 --seed 1 --quick --reference-rate 0.5 --reference-safety 0.5)
  expect 0 "" full.log "$exe" "${args[@]}" --out full
  "$exe" "${args[@]}" --out part > part.log 2>&1 &
  pid=$!
  for _ in $(seq 1 1200); do
    grep -q '^reference run:' part.log 2> /dev/null && break
    sleep 0.02
  done
  sleep 0.2
  kill -INT "$pid"
  wait "$pid"
  rc=$?
  [[ $rc -eq 3 ]] || fail "exit $rc after SIGINT, expected 3: $(cat part.log)"
  grep -q 'interrupted by SIGINT' part.log || fail "no 'interrupted by SIGINT' in: $(cat part.log)"
  incomplete part
  expect 0 "" resume.log "$exe" "${args[@]}" --out part --resume
fi
cmp -s <(timeless full/tradeoff.csv) <(timeless part/tradeoff.csv) ||
  fail "the resumed tradeoff.csv differs from the uninterrupted one: $(diff <(timeless full/tradeoff.csv) <(timeless part/tradeoff.csv))"
echo "bench_smoke.tradeoff_$case_: stopped with status 3, resumed: the accuracy columns of the uninterrupted study"
