#!/usr/bin/env bash
# sweeps.sigint: a weathering_series run interrupted by SIGINT after its first finished run
# exits with status 3 and marks series.json incomplete; --resume then writes the files of an
# uninterrupted run (the run times aside).   sigint.sh SERIES COEFFICIENTS WORK_DIR
set -u
exe=$1 coeff=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
args=(--rock basalt --coefficients "$coeff" --particles 300 --seed 1 --times 0,1,2,5,10)
fail() { echo "sweeps.sigint: $*" >&2; exit 1; }
"$exe" "${args[@]}" --out full > full.log 2>&1 || fail "the uninterrupted run failed: $(cat full.log)"
"$exe" "${args[@]}" --out part > part.log 2>&1 &
pid=$!
for _ in $(seq 1 1200); do
  [[ -s part/sweep_runs.jsonl ]] && break
  sleep 0.05
done
kill -INT "$pid"
wait "$pid"
rc=$?
[[ $rc -eq 3 ]] || fail "exit $rc after SIGINT, expected 3: $(cat part.log)"
grep -q 'interrupted by SIGINT' part.log || fail "no 'interrupted by SIGINT' in: $(cat part.log)"
grep -q '"complete": false' part/series.json || fail "series.json is not marked incomplete"
runs=$(wc -l < part/sweep_runs.jsonl)
[[ $runs -ge 1 && $runs -lt 10 ]] || fail "$runs runs in the registry after the interrupt"
"$exe" "${args[@]}" --out part --resume > resume.log 2>&1 || fail "the resume failed: $(cat resume.log)"
files=(series.csv analytic.csv fig14.svg fig15.svg $(cd full && ls curves/*.csv fig16/*.svg))
[[ ${#files[@]} -eq 18 ]] || fail "full/ holds ${#files[@]} result files, expected 18"
for f in "${files[@]}"; do
  cmp -s "full/$f" "part/$f" || fail "part/$f differs from full/$f"
done
cmp -s <(cut -d, -f1-17 full/series_details.csv) <(cut -d, -f1-17 part/series_details.csv) ||
  fail "series_details.csv differs"
echo "sweeps.sigint: interrupted after $runs of 10 runs (exit 3), resumed: the same files"
