#!/bin/sh
# tests/cli_refine.sh — facerender fit --refine / --levels: the refined mask (version 2),
# the report and JSON, the defaults for grids and meshes, and bad options.
. "$(dirname "$0")/cli_lib.sh"

check synth_grid $FR synth -o "$T/face.fsg" --rows 100 --cols 100 --landmarks "$T/face.fsl"

# A grid is not refined unless asked: the plain mask, version 1.
check fit_grid_default $FR fit "$T/face.fsg" -o "$T/plain.fsm" --landmarks "$T/face.fsl" --json
cp "$T/out" "$T/fit_plain"
head -n 1 "$T/plain.fsm" | grep -q '^facespline-mask 1$' && ok grid_default_is_unrefined || no grid_default_is_unrefined
grep -q '"refine"' "$T/out" && no grid_default_reports_no_overlays || ok grid_default_reports_no_overlays

check fit_grid_refined $FR fit "$T/face.fsg" -o "$T/ref.fsm" --landmarks "$T/face.fsl" --refine mouth,eyes --levels 2 --json
cp "$T/out" "$T/fit_ref"
head -n 1 "$T/ref.fsm" | grep -q '^facespline-mask 2$' && ok refined_mask_is_version_2 || no refined_mask_is_version_2
[ "$(grep -c '^overlay ' "$T/ref.fsm")" = 4 ] && ok refined_mask_has_four_overlays || no refined_mask_has_four_overlays
grep -q '"refine": {"control_points": 320, "overlays": \[{"name": "mouth", "level": 1, "control_points": 55' "$T/out" \
  && ok json_gives_the_overlay_counts || no json_gives_the_overlay_counts
# every overlay lowers the rms of its samples
n=$(grep -o '"rms_before": [0-9.e+-]*, "rms_after": [0-9.e+-]*' "$T/out" | awk -F'[:,]' '$4 < $2 { n++ } END { print n + 0 }')
[ "$n" = 4 ] && ok json_region_rms_drops || no "json_region_rms_drops ($n of 4)"
# the base is the same as the unrefined fit's
grep '^cp ' "$T/plain.fsm" >"$T/a"; grep '^cp ' "$T/ref.fsm" >"$T/b"
cmp -s "$T/a" "$T/b" && ok refine_keeps_the_base || no refine_keeps_the_base
check fit_text_report $FR fit "$T/face.fsg" -o "$T/m1.fsm" --landmarks "$T/face.fsl" --refine mouth
grep -q '^refine  *55 overlay control points' "$T/out" && grep -q '^  mouth  1  ' "$T/out" \
  && ok text_report_gives_the_overlays || no text_report_gives_the_overlays
[ "$(grep -c '^overlay ' "$T/m1.fsm")" = 1 ] && ok refine_mouth_is_one_overlay || no refine_mouth_is_one_overlay
# the refined mask reads, evaluates and renders
check eval_reads_refined $FR eval "$T/ref.fsm" "$T/face.fsg" --landmarks "$T/face.fsl"
# eval measures the refined surface: the same base with its overlays lies closer to the
# samples than the plain fit (the overlays were fitted to its residual)
$FR eval "$T/ref.fsm" "$T/face.fsg" --landmarks "$T/face.fsl" --json >"$T/e_ref" 2>/dev/null
$FR eval "$T/plain.fsm" "$T/face.fsg" --landmarks "$T/face.fsl" --json >"$T/e_plain" 2>/dev/null
cr=$(grep -o '"rms_closest": [-0-9.e+]*' "$T/e_ref" | awk '{ print $2 }')
cp=$(grep -o '"rms_closest": [-0-9.e+]*' "$T/e_plain" | awk '{ print $2 }')
awk -v r="$cr" -v p="$cp" 'BEGIN { exit !(r > 0 && p > 0 && r < 0.95 * p) }' \
  && ok eval_of_the_refined_mask_reads_below_its_base || no "eval_of_the_refined_mask_reads_below_its_base ($cr vs $cp)"
# The report's figures are those of the mask written: eval, reading that mask back from
# its file, measures the same (the fit sums two halves of the grid, so the last digits
# may differ: 1e-7 relative); the base fit's go in "refine"'s "base", and they are the
# plain fit's own, from a run without overlays.
num() { grep -o "\"$2\": [-0-9.e+]*" "$1" | head -n 1 | awk '{ print $2 }'; }
for key in rms max rms_closest max_closest; do
  a=$(num "$T/fit_ref" $key) b=$(num "$T/e_ref" $key)
  awk -v a="$a" -v b="$b" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(b > 0 && d <= 1e-7 * b) }' \
    && ok "fit_reports_the_refined_mask_$key" || no "fit_reports_the_refined_mask_$key (fit $a, eval $b)"
  a=$(sed 's/.*"base": {//' "$T/fit_ref" | grep -o "\"$key\": [-0-9.e+]*" | head -n 1 | awk '{ print $2 }')
  b=$(num "$T/fit_plain" $key)
  [ -n "$a" ] && [ "$a" = "$b" ] && ok "fit_reports_the_base_fit_$key" || no "fit_reports_the_base_fit_$key (base $a, plain fit $b)"
done
b=$(num "$T/fit_plain" rms_closest)
$FR fit "$T/face.fsg" -o "$T/ref2.fsm" --landmarks "$T/face.fsl" --refine mouth,eyes --levels 2 >"$T/out" 2>/dev/null
a=$(awk '$1 == "rms_closest" { print $2 }' "$T/out") c=$(awk '$1 == "base" { print $7 }' "$T/out")
awk -v a="$a" -v e="$(num "$T/e_ref" rms_closest)" -v c="$c" -v b="$b" \
  'BEGIN { d = a - e; if (d < 0) d = -d; g = c - b; if (g < 0) g = -g; exit !(e > 0 && d <= 1e-5 * e && b > 0 && g <= 1e-5 * b) }' \
  && ok text_report_gives_the_refined_and_the_base_figures || { no "text_report_gives_the_refined_and_the_base_figures ($a, base $c)"; sed 's/^/  /' "$T/out"; }
check fit_refine_none $FR fit "$T/face.fsg" -o "$T/none.fsm" --refine none
head -n 1 "$T/none.fsm" | grep -q '^facespline-mask 1$' && ok refine_none_is_plain || no refine_none_is_plain

# bad options: usage errors, nothing written
for bad in foo mouth, mouth,mouth ,eyes "" MOUTH eyes,nose; do
  expect_exit "refine_rejects_'$bad'" 2 "--refine" $FR fit "$T/face.fsg" -o "$T/bad.fsm" --refine "$bad"
done
for bad in 0 3 x -1 1.5; do
  expect_exit "levels_rejects_'$bad'" 2 "--levels" $FR fit "$T/face.fsg" -o "$T/bad.fsm" --refine mouth --levels "$bad"
done
expect_exit levels_needs_regions 2 "refine none" $FR fit "$T/face.fsg" -o "$T/bad.fsm" --refine none --levels 2
expect_exit refine_needs_a_value 2 "needs a value" $FR fit "$T/face.fsg" -o "$T/bad.fsm" --refine
[ -e "$T/bad.fsm" ] && no bad_options_write_nothing || ok bad_options_write_nothing

# A mesh is refined by default (mouth and eyes, two levels), and the features still land.
# (the run cli_fit.sh and cli_export_holes.sh check too: made once, tests/cli_lib.sh)
shared ict_head fit data/ict/generic_neutral_mesh.obj.gz --json
cp "$SR.fsm" "$T/head.fsm"; cp "$SR.out" "$T/out"; cp "$SR.err" "$T/err"
[ "$(cat "$SR.rc")" = 0 ] && ok fit_mesh_default || { no fit_mesh_default; sed 's/^/  /' "$T/err"; }
[ "$(grep -c '^overlay ' "$T/head.fsm")" = 4 ] && ok mesh_default_is_refined || no mesh_default_is_refined
wf=$(grep -o '"mask_error": [-0-9.e+]*' "$T/out" | awk '{ if ($2 > m) m = $2 } END { print m + 0 }')
awk -v f="$wf" 'BEGIN { exit !(f > 0 && f <= 0.10) }' && ok refined_features_land || no "refined_features_land (worst $wf)"
# the head's report: the refined surface lies closer to the mesh's samples than the base
a=$(num "$T/out" rms_closest) b=$(sed 's/.*"base": {//' "$T/out" | grep -o '"rms_closest": [-0-9.e+]*' | head -n 1 | awk '{ print $2 }')
awk -v a="$a" -v b="$b" 'BEGIN { exit !(a > 0 && b > 0 && a < b) }' \
  && ok mesh_report_gives_the_refined_rms_below_the_base || no "mesh_report_gives_the_refined_rms_below_the_base ($a vs base $b)"
exit 0
