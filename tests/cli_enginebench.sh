#!/bin/sh
# tests/cli_enginebench.sh — enginebench prints its five cases as CSV, each at the default
# 61 x 79 grid with a positive time, runs one case alone with --case, and refuses a bad
# option or case as a usage error.
B=${BUILD:-build}
EB="$B/enginebench"
st=0
ok() { echo "ok $1"; }
bad() { echo "not ok $1${2:+: $2}"; st=1; }
if [ ! -x "$EB" ]; then echo "skip enginebench (not built)"; exit 0; fi

out=$("$EB" --csv --frames 20) || bad enginebench_runs "exit $?"
[ "$(echo "$out" | sed -n 1p)" = "case,vertices,ns_per_frame" ] && ok enginebench_csv_header ||
  bad enginebench_csv_header "$(echo "$out" | sed -n 1p)"
cases=$(echo "$out" | awk -F, 'NR > 1 && NR <= 6 && $2 == 4819 && $3 > 0 { printf "%s ", $1 }')
[ "$cases" = "copy pose tessellate pose_tessellate pose_tessellate_refined " ] && ok enginebench_five_cases ||
  bad enginebench_five_cases "$cases"
echo "$out" | grep -q '^# pose_tessellate_refined / pose_tessellate = [0-9.]* (target <= 1.5), 320 overlay control points' &&
  ok enginebench_reports_the_refined_ratio || bad enginebench_reports_the_refined_ratio
echo "$out" | grep -q '^# median of 20 frames, 61 x 79 grid, 154208 bytes a frame; pose_tessellate / copy = ' &&
  ok enginebench_reports_the_ratio || bad enginebench_reports_the_ratio
one=$("$EB" --csv --frames 5 --case pose_tessellate_refined) || bad enginebench_one_case_runs "exit $?"
[ "$(echo "$one" | grep -v '^#' | awk -F, 'NR > 1 && $2 == 4819 && $3 > 0 { printf "%s ", $1 }')" = "pose_tessellate_refined " ] &&
  ! echo "$one" | grep -q 'pose_tessellate / copy' && ok enginebench_one_case_alone ||
  bad enginebench_one_case_alone "$one"
"$EB" --frames 5 --case tesselate >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] && ok enginebench_unknown_case_is_usage || bad enginebench_unknown_case_is_usage "exit $rc"
"$EB" --frames 0 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] && ok enginebench_bad_option_is_usage || bad enginebench_bad_option_is_usage "exit $rc"
exit $st
