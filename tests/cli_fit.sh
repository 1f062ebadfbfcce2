#!/bin/sh
# tests/cli_fit.sh — facerender synth, fit, eval end to end: outputs, JSON, exit codes,
# error messages naming file, line and field, and no output left behind on failure.
FR=${FACERENDER:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
n=0
ok() { echo "ok $*"; }
no() { echo "not ok $*"; }
check() { # check NAME COMMAND...: passes when the command succeeds
  name=$1; shift
  if "$@" >"$T/out" 2>"$T/err"; then ok "$name"; else no "$name"; sed 's/^/  /' "$T/err"; fi
}
expect_exit() { # expect_exit NAME CODE PATTERN COMMAND...: exit code and a stderr pattern
  name=$1 code=$2 pat=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err"; then ok "$name"
  else no "$name (exit $rc, want $code; stderr:)"; sed 's/^/  /' "$T/err"; fi
}
json_field() { # json_field FILE KEY: the number after "KEY":
  sed -n "s/.*\"$2\": \([-0-9.e+]*\).*/\1/p" "$1"
}

check synth_writes_grid_and_landmarks $FR synth -o "$T/face.fsg" --rows 80 --cols 90 --landmarks "$T/face.fsl"
head -n 2 "$T/face.fsg" | grep -q '^size 80 90$' && ok synth_grid_has_its_size || no synth_grid_has_its_size
grep -q '^right_eye ' "$T/face.fsl" && ok synth_landmarks_name_the_features || no synth_landmarks_name_the_features

check fit_json_reports_the_figures $FR fit "$T/face.fsg" -o "$T/face.fsm" --json
for key in points rms max rms_closest max_closest corrections ms; do
  v=$(json_field "$T/out" $key)
  [ -n "$v" ] && ok "fit_json_has_$key" || no "fit_json_has_$key"
done
grep -q '"param": "equidistant"' "$T/out" && ok fit_defaults_to_equidistant_without_landmarks || no fit_defaults_to_equidistant_without_landmarks
[ "$(json_field "$T/out" points)" = 7200 ] && ok fit_counts_every_sample || no fit_counts_every_sample
head -n 1 "$T/face.fsm" | grep -q '^facespline-mask 1$' && ok fit_writes_a_mask || no fit_writes_a_mask
[ "$(grep -c '^cp ' "$T/face.fsm")" = 208 ] && ok mask_has_208_control_points || no mask_has_208_control_points

check fit_with_landmarks_is_pinned $FR fit "$T/face.fsg" -o "$T/pinned.fsm" --landmarks "$T/face.fsl" --json
grep -q '"param": "pinned"' "$T/out" && ok fit_defaults_to_pinned_with_landmarks || no fit_defaults_to_pinned_with_landmarks

check fit_with_corrections $FR fit "$T/face.fsg" -o "$T/corr.fsm" --correct 2 --json
c0=$(sed -n 's/.*"rounds": \[{"rms": [^,]*, "max": [^,]*, "rms_closest": \([-0-9.e+]*\).*/\1/p' "$T/out")
c2=$(json_field "$T/out" rms_closest | head -n 1)
awk -v a="$c0" -v b="$c2" 'BEGIN { exit !(b < a) }' && ok correction_lowers_rms_closest || no "correction_lowers_rms_closest ($c0 -> $c2)"

# eval of the fitted mask against its own scan gives the fit's figures.
$FR fit "$T/face.fsg" -o "$T/e.fsm" --json >"$T/fit.json" 2>/dev/null
check eval_runs $FR eval "$T/e.fsm" "$T/face.fsg" --json
a=$(json_field "$T/fit.json" rms) b=$(json_field "$T/out" rms)
[ -n "$a" ] && [ "$a" = "$b" ] && ok eval_agrees_with_fit || no "eval_agrees_with_fit ($a vs $b)"

# --texture-out writes the scan's colours beside the mask and names them in it.
mkdir -p "$T/sub"
check fit_writes_the_scan_texture $FR fit "$T/face.fsg" -o "$T/sub/tex.fsm" --texture-out tex.png
[ -s "$T/sub/tex.png" ] && head -c 8 "$T/sub/tex.png" | grep -q PNG && ok texture_png_is_beside_the_mask || no texture_png_is_beside_the_mask
grep -q '^texture tex.png$' "$T/sub/tex.fsm" && ok mask_names_its_texture || no mask_names_its_texture
expect_exit texture_out_must_be_relative_png 2 "relative .png" $FR fit "$T/face.fsg" -o "$T/x.fsm" --texture-out /abs.png

# Usage errors exit 2; bad data exits 1 with file:line: field.
expect_exit fit_without_output_is_usage 2 "required" $FR fit "$T/face.fsg"
expect_exit unknown_param_is_usage 2 "not one of" $FR fit "$T/face.fsg" -o "$T/x.fsm" --param uniform
# Pinned without --landmarks finds the points itself.
$FR fit "$T/face.fsg" -o "$T/found.fsm" --param pinned --json >"$T/out" 2>"$T/err" && grep -q '"source": "detected"' "$T/out" \
  && ok pinned_without_landmarks_finds_them || no pinned_without_landmarks_finds_them
expect_exit eval_pinned_without_landmarks_is_usage 2 "needs --landmarks" $FR eval "$T/x.fsm" "$T/face.fsg" --param pinned
expect_exit unknown_command_is_usage 2 "unknown command" $FR frobnicate
printf 'facespline-grid 1\nsize 2 2\n0 0 0\n1 0 0\n0 1\n' >"$T/bad.fsg"
expect_exit bad_grid_names_file_line_and_field 1 "bad.fsg:5: xyz" $FR fit "$T/bad.fsg" -o "$T/x.fsm"
[ ! -e "$T/x.fsm" ] && ok failed_fit_leaves_no_output || no failed_fit_leaves_no_output
ls -a "$T" | grep -q '^\.x\.fsm' && no failed_fit_leaves_no_temporary || ok failed_fit_leaves_no_temporary
printf 'facespline-grid 2\nsize 2 2\n' >"$T/v2.fsg"
expect_exit wrong_version_is_reported 1 "v2.fsg:1: version" $FR fit "$T/v2.fsg" -o "$T/x.fsm"
expect_exit missing_file_is_reported 1 "nonexistent.fsg" $FR fit "$T/nonexistent.fsg" -o "$T/x.fsm"
printf 'facespline-landmarks 1\nright_eye 10 10\nleft_eye 10 5\nright_mouth 20 10\nleft_mouth 20 15\n' >"$T/bad.fsl"
expect_exit inconsistent_landmarks_are_reported 1 "bad.fsl" $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/bad.fsl"
# Pinned fits correct three rounds by default; --correct 0 turns it off.
$FR fit "$T/face.fsg" -o "$T/p.fsm" --landmarks "$T/face.fsl" --json >"$T/p.json" 2>/dev/null
[ "$(json_field "$T/p.json" corrections)" = 3 ] && ok pinned_fit_corrects_three_rounds_by_default || no pinned_fit_corrects_three_rounds_by_default
# 80 x 90 is under twice 50 samples a side: the first round's stage runs on every sample
cr=$(json_field "$T/p.json" coarse_rounds)
[ -n "$cr" ] && [ "$cr" -ge 1 ] && ok fit_json_reports_the_coarse_stage || no "fit_json_reports_the_coarse_stage ($cr)"
$FR fit "$T/face.fsg" -o "$T/p.fsm" --landmarks "$T/face.fsl" --correct 0 --json >"$T/p.json" 2>/dev/null
[ "$(json_field "$T/p.json" corrections)" = 0 ] && ok correct_0_turns_correction_off || no correct_0_turns_correction_off

# A hole over the whole support of control point (6, 8) (grid rows 24..55, cols 35..62 of
# 80 x 90: u in (3, 7), w in (5, 9)) fits with the default smoothness term and fails
# without it, naming the control point.
awk 'NR <= 3 { print; next } { k = NR - 4; g = int(k / 90); h = k % 90
     if (g >= 24 && g <= 55 && h >= 35 && h <= 62) print "nan"; else print }' "$T/face.fsg" >"$T/hole.fsg"
check hole_fits_with_smoothing $FR fit "$T/hole.fsg" -o "$T/hole.fsm"
expect_exit hole_fails_without_smoothing 1 "control point (6, 8)" $FR fit "$T/hole.fsg" -o "$T/x.fsm" --smooth 0
check smooth_and_hold_values_are_accepted $FR fit "$T/face.fsg" -o "$T/x.fsm" --landmarks "$T/face.fsl" --smooth 0.01 --hold 1
for bad in -1 nan 1e7 x; do
  expect_exit "bad_smooth_${bad}_is_usage" 2 "\--smooth: '$bad'" $FR fit "$T/face.fsg" -o "$T/x.fsm" --smooth "$bad"
done
expect_exit bad_hold_is_usage 2 "\--hold: '30'" $FR fit "$T/face.fsg" -o "$T/x.fsm" --hold 30

# A previous output survives a failed run untouched.
cp "$T/face.fsm" "$T/keep.fsm"
$FR fit "$T/bad.fsg" -o "$T/keep.fsm" >/dev/null 2>&1
cmp -s "$T/face.fsm" "$T/keep.fsm" && ok failed_fit_keeps_the_old_output || no failed_fit_keeps_the_old_output

# fit MESH: imported first with import's options; its texture colours the scan, whose
# colours go beside the mask.
$FR fit data/fran/fran_cut.vtk --region 150:380,200:310 --param equidistant --texture data/fran/fran_cut.png \
  -o "$T/mesh.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && ok fit_mesh_imports_and_fits || { no "fit_mesh_imports_and_fits (exit $rc)"; sed 's/^/  /' "$T/err"; }
[ -s "$T/mesh_texture.png" ] && grep -q '^texture mesh_texture.png' "$T/mesh.fsm" && ok fit_mesh_writes_its_texture_beside_the_mask ||
  no fit_mesh_writes_its_texture_beside_the_mask
grep -q '"frame": {"origin": \[' "$T/out" && grep -q '"window": {"y_top": ' "$T/out" && ok fit_mesh_json_has_the_frame ||
  no fit_mesh_json_has_the_frame
rms=$(json_field "$T/out" rms_closest)
awk -v r="$rms" 'BEGIN { exit !(r > 0 && r < 0.002) }' && ok fit_mesh_is_within_2mm || no "fit_mesh_is_within_2mm ($rms)"
# Pinned with a landmarks file: the JSON says where the points are and where the mask put them.
printf 'facespline-landmarks 1\nright_eye 60 70\nleft_eye 60 130\nright_mouth 140 80\nleft_mouth 140 120\n' >"$T/m.fsl"
$FR fit data/fran/fran_cut.vtk --region 150:380,200:310 --landmarks "$T/m.fsl" -o "$T/mp.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && grep -q '"param": "pinned"' "$T/out" && grep -q '"landmarks": {"source": "file", "eye_distance": ' "$T/out" &&
  grep -q '"left_mouth": {"row": 140, "col": 120, "xyz": \[' "$T/out" && grep -q '"mask_error": ' "$T/out" &&
  ok fit_mesh_json_reports_the_points || { no "fit_mesh_json_reports_the_points (exit $rc)"; sed 's/^/  /' "$T/err"; }
expect_exit fit_grid_refuses_import_options 2 "import a mesh" $FR fit "$T/face.fsg" -o "$T/x.fsm" --region whole
expect_exit fit_mesh_region_and_axis_conflict 2 "give one of them" $FR fit data/fran/fran_cut.vtk --axis 0 0 --region whole -o "$T/x.fsm"
expect_exit fit_mesh_bad_region_is_usage 2 "--region" $FR fit data/fran/fran_cut.vtk --region 3:2,0:1 -o "$T/x.fsm"
$FR fit data/ict/generic_neutral_mesh.obj.gz -o "$T/head.fsm" --json >"$T/out" 2>"$T/err" && grep -q '"source": "detected"' "$T/out" \
  && ok fit_mesh_finds_the_points || no fit_mesh_finds_the_points
# The documented accuracy of `fit MESH` (points found, pinned, three corrections by default):
# the ICT head within 0.02 eye distances rms_closest and the mask at the four features'
# Greville values within 0.10 of the points; Fran with her texture within 1.0 mm and 0.20.
worst_feature() { grep -o '"mask_error": [-0-9.e+]*' "$1" | awk '{ if ($2 > m) m = $2 } END { print m + 0 }'; }
eye=$(json_field "$T/out" eye_distance) rms=$(json_field "$T/out" rms_closest) wf=$(worst_feature "$T/out")
awk -v r="$rms" -v e="$eye" -v f="$wf" 'BEGIN { exit !(e > 0 && r / e <= 0.02 && f <= 0.10) }' &&
  ok fit_ict_head_meets_the_targets || no "fit_ict_head_meets_the_targets (rms_closest $rms, eye distance $eye, worst feature $wf)"
$FR fit data/fran/fran_cut.vtk --texture data/fran/fran_cut.png -o "$T/fran.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
rms=$(json_field "$T/out" rms_closest) wf=$(worst_feature "$T/out")
[ $rc -eq 0 ] && awk -v r="$rms" -v f="$wf" 'BEGIN { exit !(r > 0 && r <= 0.001 && f <= 0.20) }' &&
  ok fit_fran_meets_the_targets || no "fit_fran_meets_the_targets (exit $rc, rms_closest $rms m, worst feature $wf)"
exit 0
