#!/usr/bin/env bash
# validate.smoke: examples/validate on a small problem (basalt, 300 discs, seeds 101 and 102,
# t = 0 and 12 ka: Table 2's BW0 and BW1 times), the shipped set (--coefficients lithodem).
#   * every output file is written, runs.csv has one row per (seed, time): 4 rows;
#   * each error in runs.csv is (DEM - reference) / reference of its own columns (1e-8);
#   * at t = 0 Eqs. (1)-(4) give the unweathered rock, Table 2's BW0 (1e-9): the table columns
#     hold the paper's BW0 and BW1 values at 0 and 12 ka;
#   * summary.csv, recomputed here from runs.csv for every property and both measures: the mean
#     |error|, the standard deviation over the seeds of each seed's mean |error|, the worst seed
#     and its error, the number of runs (1e-8 relative); every number finite;
#   * the run stopped by --stop-after-runs 5 (exit 3, in the second seed's phase) and then
#     --resume'd prepares no sample again and writes the same runs.csv and summary.csv, byte for
#     byte, as the uninterrupted run.
#   validate_smoke.sh VALIDATE WORK_DIR
set -u
exe=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
args=(--rock basalt --particles 300 --seeds 101,102 --times 0,12)
fail() { echo "validate.smoke: $*" >&2; exit 1; }

"$exe" "${args[@]}" --jobs 2 --out full > full.out 2> full.err ||
  fail "the run failed: $(cat full.out full.err)"
for f in runs.csv summary.csv summary.json analytic_basalt.csv config.toml sweep.json \
         sweep_runs.jsonl samples/basalt_seed101.ckpt samples/basalt_seed102.ckpt \
         curves/basalt_seed101_ucs_t0ka.csv curves/basalt_seed102_tension_t12ka.csv; do
  [[ -s full/$f ]] || fail "validate did not write $f"
done
grep -q "out-of-sample errors" full.out || fail "no summary table on stdout: $(cat full.out)"
grep -q '"complete": true' full/summary.json || fail "summary.json is not marked complete"

# Every (seed, time) reported, once.
rows=$(tail -n +2 full/runs.csv | cut -d, -f1-3 | sort -u | tr '\n' ' ')
[[ $rows == "basalt,101,0 basalt,101,12 basalt,102,0 basalt,102,12 " ]] ||
  fail "runs.csv has the rows '$rows', expected basalt x {101, 102} x {0, 12} ka once each"
[[ $(tail -n +2 full/runs.csv | wc -l) -eq 4 ]] || fail "runs.csv has not 4 rows"

# The columns by name.
col() { head -1 full/runs.csv | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
checks=$(
  for p in E nu sigma_c sigma_t; do
    u=_Pa; [[ $p == nu ]] && u=
    echo "$p $(col ${p}_dem$u) $(col ${p}_eq$u) $(col ${p}_eq_err) $(col ${p}_table$u) $(col ${p}_table_err)"
  done)
# The errors of runs.csv against their own columns; Eqs. at 0 ka against BW0 (Table 2).
awk -F, -v checks="$checks" '
  function rel(a, b) { return (a - b) / b }
  function near(a, b, tol) { d = a - b; if (d < 0) d = -d; s = (b < 0 ? -b : b); return d <= tol * (s > 1e-30 ? s : 1) }
  BEGIN { n = split(checks, L, "\n"); bw0["E"] = 46.51e9; bw0["nu"] = 0.19; bw0["sigma_c"] = 172.55e6; bw0["sigma_t"] = 27.46e6
          bw1["E"] = 20.63e9; bw1["nu"] = 0.26; bw1["sigma_c"] = 93.2e6; bw1["sigma_t"] = 16.25e6 }
  NR > 1 {
    for (k = 1; k <= n; ++k) {
      split(L[k], c, " ")
      if (!near(rel($c[2], $c[3]), $c[4], 1e-8)) { print "row " NR ": " c[1] "_eq_err " $c[4] " is not (" $c[2] " - " $c[3] ") / " $c[3]; bad = 1 }
      if (!near(rel($c[2], $c[5]), $c[6], 1e-8)) { print "row " NR ": " c[1] "_table_err " $c[6] " is not (" $c[2] " - " $c[5] ") / " $c[5]; bad = 1 }
      ref = ($3 == 0 ? bw0[c[1]] : bw1[c[1]])
      if (!near($c[5], ref, 1e-9)) { print "row " NR ": " c[1] "_table " $c[5] ", Table 2 gives " ref; bad = 1 }
      if ($3 == 0 && !near($c[3], ref, 1e-9)) { print "row " NR ": " c[1] "_eq at 0 ka " $c[3] ", BW0 " ref; bad = 1 }
    }
  }
  END { exit bad }' full/runs.csv || fail "runs.csv is not consistent (above)"

# summary.csv recomputed from runs.csv.
sums=$(awk -F, -v checks="$checks" '
  BEGIN { n = split(checks, L, "\n") }
  NR > 1 {
    for (k = 1; k <= n; ++k) {
      split(L[k], c, " ")
      for (m = 0; m < 2; ++m) {
        e = $c[m == 0 ? 4 : 6]; if (e < 0) e = -e
        key = c[1] (m == 0 ? ",eq" : ",table")
        sum[key] += e; cnt[key]++; ss[key "," $2] += e; sc[key "," $2]++
        seeds[$2] = 1; keys[key] = 1
      }
    }
  }
  END {
    for (key in keys) {
      ns = 0; tot = 0; worst = -1
      for (s in seeds) { v = ss[key "," s] / sc[key "," s]; sm[s] = v; tot += v; ns++; if (v > worst) { worst = v; ws = s } }
      mean = tot / ns; q = 0
      for (s in seeds) q += (sm[s] - mean) * (sm[s] - mean)
      printf "%s %d %.12g %.12g %s %.12g\n", key, cnt[key], sum[key] / cnt[key], sqrt(q / (ns - 1)), ws, worst
    }
  }' full/runs.csv)
[[ $(echo "$sums" | wc -l) -eq 8 ]] || fail "recomputed $(echo "$sums" | wc -l) summaries, expected 8"
while read -r key n mean sd ws worst; do
  IFS=, read -r prop measure <<< "$key"
  line=$(grep "^basalt,$prop,$measure," full/summary.csv) || fail "summary.csv has no row $prop $measure"
  awk -F, -v n="$n" -v mean="$mean" -v sd="$sd" -v ws="$ws" -v worst="$worst" -v what="$prop $measure" '
    function near(a, b) { d = a - b; if (d < 0) d = -d; s = (b < 0 ? -b : b); return d <= 1e-8 * s + 1e-15 }
    function finite(x) { return x == x + 0 && x != "" && x !~ /nan|inf/ }
    {
      for (k = 6; k <= 13; ++k) if (!finite($k)) { print what ": column " k " = " $k " is not finite"; bad = 1 }
      if ($4 != n || $5 != 0) { print what ": runs " $4 " (not finite " $5 "), expected " n " (0)"; bad = 1 }
      if (!near($6, mean)) { print what ": mean |error| " $6 ", recomputed " mean; bad = 1 }
      if (!near($7, sd)) { print what ": sd over seeds " $7 ", recomputed " sd; bad = 1 }
      if ($8 != ws || !near($9, worst)) { print what ": worst seed " $8 " (" $9 "), recomputed " ws " (" worst ")"; bad = 1 }
      if (!($10 >= $9)) { print what ": the worst run " $10 " is below the worst seed mean " $9; bad = 1 }
    }
    END { exit bad }' <<< "$line" || fail "summary.csv does not follow from runs.csv (above)"
done <<< "$sums"

# Stopped after 5 runs (the second seed's sample prepared, one of its runs done), resumed.
"$exe" "${args[@]}" --stop-after-runs 5 --out part > part.out 2> part.err
rc=$?
[[ $rc -eq 3 ]] || fail "exit $rc with --stop-after-runs 5, expected 3: $(cat part.err)"
grep -q '"complete": false' part/summary.json || fail "the stopped run's summary.json is not marked incomplete"
"$exe" "${args[@]}" --resume --out part > resume.out 2> resume.err ||
  fail "--resume failed: $(cat resume.err)"
grep -q "preparing" resume.err && fail "--resume prepared a sample again: $(cat resume.err)"
for f in runs.csv summary.csv; do
  cmp -s full/$f part/$f || fail "the resumed run wrote another $f than the uninterrupted one"
done
echo "validate.smoke: 4 runs reported, summary.csv recomputed from runs.csv, --resume after --stop-after-runs 5 gives the same runs.csv"
