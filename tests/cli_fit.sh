#!/bin/sh
# tests/cli_fit.sh — facerender synth, fit, eval end to end: outputs, JSON, exit codes,
# error messages naming file, line and field, and no output left behind on failure.
. "$(dirname "$0")/cli_lib.sh"
n=0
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

check fit_with_landmarks_is_registered $FR fit "$T/face.fsg" -o "$T/pinned.fsm" --landmarks "$T/face.fsl" --json
grep -q '"param": "registered"' "$T/out" && ok fit_defaults_to_registered_with_landmarks || no fit_defaults_to_registered_with_landmarks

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

# ---- smoothing auto (the default): what the data decide ----
# A complete grid: every control point decided, the plain least-squares fit on the
# separable path; the report and --json say so.
$FR fit "$T/face.fsg" -o "$T/a.fsm" --json >"$T/a.json" 2>"$T/err"
grep -q '"path": "separable", "smooth_mode": "auto", "smooth": 0, "undetermined": 0, ' "$T/a.json" &&
  ok auto_fits_a_complete_grid_without_the_term_on_the_separable_path || no "auto_fits_a_complete_grid_without_the_term_on_the_separable_path ($(cut -c1-160 "$T/a.json"))"
$FR fit "$T/face.fsg" -o "$T/a.fsm" --smooth auto >"$T/out" 2>"$T/err" &&
  grep -q '^smooth       0   (auto: the data decide every control point)$' "$T/out" &&
  ok smooth_auto_is_accepted_and_reported || { no smooth_auto_is_accepted_and_reported; sed 's/^/  /' "$T/out" "$T/err"; }
# The hole above empties the support of control point (6, 8) and of no other (its rows
# cover u in (3, 7), its columns w in (5, 9), the support of (6, 8) alone): auto counts one
# control point the data do not decide and fills it with the default λ.
$FR fit "$T/hole.fsg" -o "$T/hole.fsm" --json >"$T/out" 2>"$T/err"
grep -q '"smooth_mode": "auto", "smooth": 0.0001, "undetermined": 1, ' "$T/out" &&
  ok auto_smooths_where_a_hole_empties_one_support || { no auto_smooths_where_a_hole_empties_one_support; cut -c1-200 "$T/out"; }
# grid R C FILE [HOLE]: a smooth surface on R x C samples; HOLE "G0 G1 H0 H1" leaves rows
# G0..G1, columns H0..H1 out.
grid() {
  awk -v R="$1" -v C="$2" -v hole="${4:-}" 'BEGIN {
    n = split(hole, b, " "); printf "facespline-grid 1\nsize %d %d\n", R, C
    for (g = 0; g < R; g++) for (h = 0; h < C; h++) {
      if (n == 4 && g >= b[1] && g <= b[2] && h >= b[3] && h <= b[4]) { print "nan"; continue }
      th = (h / (C - 1) - 0.5) * 2; y = 0.1 - 0.2 * g / (R - 1)
      printf "%.17g %.17g %.17g\n", 0.1 * sin(th), y, 0.1 * cos(th) + 0.01 * sin(5 * y) } }' >"$3"
}
# A hole over rows 24..71 and columns 35..75 of 80 x 90 (u in (3, 9), w in (5, 11): the
# supports of rows 6..8 and columns 8..10 of the net, 9 control points) is filled; one over
# rows 24..79, columns 21..89 (u in (3, 10], w in (3, 13]: rows 6..12, columns 6..15, 70
# control points, and the few beside it whose data lie only at their support's edge) is
# refused: more than the 20 auto leaves to the smoothness term.
grid 80 90 "$T/h9.fsg" "24 71 35 75"
$FR fit "$T/h9.fsg" -o "$T/h9.fsm" --json >"$T/out" 2>"$T/err"
grep -q '"smooth": 0.0001, "undetermined": 9, ' "$T/out" && ok auto_counts_nine_emptied_supports || { no auto_counts_nine_emptied_supports; cut -c1-200 "$T/out" "$T/err"; }
grid 80 90 "$T/h70.fsg" "24 79 21 89"
$FR fit "$T/h70.fsg" -o "$T/h70.fsm" --smooth 1e-4 --json >"$T/out" 2>"$T/err"; rc=$?
n70=$(json_field "$T/out" undetermined)
[ $rc -eq 0 ] && [ -s "$T/h70.fsm" ] && [ "$n70" -ge 70 ] &&
  grep -q "warning: .*h70.fsg: $n70 of the 208 control points are not decided by the data: --smooth 0.0001 alone shapes them" "$T/err" &&
  ok explicit_smooth_fits_the_hole_with_a_warning || { no "explicit_smooth_fits_the_hole_with_a_warning (exit $rc, $n70 undetermined)"; sed 's/^/  /' "$T/err"; }
rm -f "$T/h70.fsm"
expect_exit auto_refuses_a_hole_over_70_supports 1 "cp: $n70 of the 208 control points ([0-9]* %) are not decided by the data, the first (" \
  $FR fit "$T/h70.fsg" -o "$T/h70.fsm"
grep -q -- "--smooth LAMBDA .* insists" "$T/err" && ok auto_refusal_says_smooth_insists || no auto_refusal_says_smooth_insists
[ ! -e "$T/h70.fsm" ] && ! ls -a "$T" | grep -q '^\.h70' && ok auto_refusal_writes_nothing || no auto_refusal_writes_nothing
# Fewer valid samples than the 208 control points: an error naming the count, nothing
# written; --smooth LAMBDA insists, with a warning.
grid 2 2 "$T/g2.fsg"
grid 13 13 "$T/g13.fsg"
expect_exit auto_refuses_a_2x2_grid 1 "points: 4 valid samples cannot decide the 208 control points" $FR fit "$T/g2.fsg" -o "$T/g2.fsm"
expect_exit auto_refuses_a_13x13_grid 1 "points: 169 valid samples cannot decide the 208 control points" $FR fit "$T/g13.fsg" -o "$T/g13.fsm"
[ ! -e "$T/g2.fsm" ] && [ ! -e "$T/g13.fsm" ] && ! ls -a "$T" | grep -q '^\.g' && ok small_grid_refusals_write_nothing || no small_grid_refusals_write_nothing
$FR fit "$T/g2.fsg" -o "$T/g2.fsm" --smooth 1e-4 >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && [ -s "$T/g2.fsm" ] && grep -q "warning: .*g2.fsg: 4 valid samples for the 208 control points" "$T/err" &&
  ok explicit_smooth_fits_a_2x2_grid_with_a_warning || { no "explicit_smooth_fits_a_2x2_grid_with_a_warning (exit $rc)"; sed 's/^/  /' "$T/err"; }
# A 16 x 16 grid decides every control point (16 columns for the 16 of the net): no term.
grid 16 16 "$T/g16.fsg"
$FR fit "$T/g16.fsg" -o "$T/g16.fsm" --json >"$T/out" 2>"$T/err" && grep -q '"smooth": 0, "undetermined": 0, ' "$T/out" &&
  ok auto_fits_16x16_without_the_term || { no auto_fits_16x16_without_the_term; cut -c1-200 "$T/out" "$T/err"; }
# Pinned: a 12 x 12 grid with points 5 samples apart (144 samples) is refused by the count;
# a 3 x 3 grid leaves no room for four points 3 samples apart and is refused for them.
grid 12 12 "$T/g12.fsg"
printf 'facespline-landmarks 1\nright_eye 3 3\nleft_eye 3 8\nright_mouth 8 3\nleft_mouth 8 8\n' >"$T/g12.fsl"
expect_exit auto_refuses_a_pinned_12x12_grid 1 "points: 144 valid samples cannot decide" $FR fit "$T/g12.fsg" -o "$T/g12.fsm" --landmarks "$T/g12.fsl"
grid 3 3 "$T/g3.fsg"
printf 'facespline-landmarks 1\nright_eye 0.5 0.5\nleft_eye 0.5 1.5\nright_mouth 1.5 0.5\nleft_mouth 1.5 1.5\n' >"$T/g3.fsl"
expect_exit pinned_3x3_is_refused 1 "g3.fsl: left_eye: right_eye and left_eye are 1 samples apart" $FR fit "$T/g3.fsg" -o "$T/g3.fsm" --landmarks "$T/g3.fsl"
[ ! -e "$T/g12.fsm" ] && [ ! -e "$T/g3.fsm" ] && ok pinned_refusals_write_nothing || no pinned_refusals_write_nothing

# ---- landmarks closer than a few samples ----
printf 'facespline-landmarks 1\nright_eye 40 45\nleft_eye 40 45.000001\nright_mouth 40.000001 45\nleft_mouth 40.000001 45.000001\n' >"$T/close.fsl"
expect_exit fit_refuses_landmarks_within_a_millionth_of_a_sample 1 "close.fsl: left_eye: right_eye and left_eye are 1e-06 samples apart: the points must be at least 3 samples apart" \
  $FR fit "$T/face.fsg" -o "$T/close.fsm" --landmarks "$T/close.fsl"
printf 'facespline-landmarks 1\nright_eye 30 30\nleft_eye 30 60\nright_mouth 55 58\nleft_mouth 55 60\n' >"$T/close2.fsl"
expect_exit fit_refuses_mouth_corners_two_samples_apart 1 "close2.fsl: left_mouth: right_mouth and left_mouth are 2 samples apart" \
  $FR fit "$T/face.fsg" -o "$T/close.fsm" --landmarks "$T/close2.fsl"
[ ! -e "$T/close.fsm" ] && ok landmark_refusals_write_nothing || no landmark_refusals_write_nothing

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
# With a landmarks file (registered, the default): the JSON says where the points are and where the mask put them.
printf 'facespline-landmarks 1\nright_eye 60 70\nleft_eye 60 130\nright_mouth 140 80\nleft_mouth 140 120\n' >"$T/m.fsl"
$FR fit data/fran/fran_cut.vtk --region 150:380,200:310 --landmarks "$T/m.fsl" -o "$T/mp.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && grep -q '"param": "registered"' "$T/out" && grep -q '"landmarks": {"source": "file", "eye_distance": ' "$T/out" &&
  grep -q '"left_mouth": {"row": 140, "col": 120, "xyz": \[' "$T/out" && grep -q '"mask_error": ' "$T/out" &&
  ok fit_mesh_json_reports_the_points || { no "fit_mesh_json_reports_the_points (exit $rc)"; sed 's/^/  /' "$T/err"; }
expect_exit fit_grid_refuses_import_options 2 "import a mesh" $FR fit "$T/face.fsg" -o "$T/x.fsm" --region whole
expect_exit fit_mesh_region_and_axis_conflict 2 "give one of them" $FR fit data/fran/fran_cut.vtk --axis 0 0 --region whole -o "$T/x.fsm"
expect_exit fit_mesh_bad_region_is_usage 2 "--region" $FR fit data/fran/fran_cut.vtk --region 3:2,0:1 -o "$T/x.fsm"
# (the run cli_refine.sh and cli_export_holes.sh check too: made once, tests/cli_lib.sh)
shared ict_head fit data/ict/generic_neutral_mesh.obj.gz --json
cp "$SR.fsm" "$T/head.fsm"; cp "$SR.out" "$T/out"; cp "$SR.err" "$T/err"
[ "$(cat "$SR.rc")" = 0 ] && grep -q '"source": "detected"' "$T/out" \
  && ok fit_mesh_finds_the_points || no fit_mesh_finds_the_points
# ict_errors JSON: the lateral errors (in the head frame's x y plane, over the true eye
# distance) of the detected points and of the mask at the four features' Greville values
# against the ICT head's true points, the model's own landmark vertices (the 68-point
# layout's vertex_indices.json: the eye centre the mean of points 36-41 and 42-47, the
# mouth corners points 48 and 54; test_import.c uses the same), taken into the head frame
# `fit --json` reports. Lateral, since the model's eye landmark (the lid contour's mean)
# lies about 4 mm behind the cornea the scan sees. Prints "DETECTED_WORST MASK_WORST".
ict_errors() {
  js=$1
  arr() { sed -n "s/.*\"$1\": \[\([^]]*\)\].*/\1/p" "$js" | head -n 1 | tr -d ','; }
  feat() { sed -n "s/.*\"$1\": {[^}]*\"xyz\": \[\([^]]*\)\], \"mask_xyz\": \[\([^]]*\)\].*/\1 \2/p" "$js" | tr -d ','; }
  gzip -dc data/ict/generic_neutral_mesh.obj.gz | awk -v o="$(arr origin)" -v fx="$(arr x)" -v fy="$(arr y)" \
    -v re="$(feat right_eye)" -v le="$(feat left_eye)" -v rm="$(feat right_mouth)" -v lm="$(feat left_mouth)" '
    BEGIN { split("1507 1542 1537 1528 1518 1511", r); split("3742 3751 3756 3721 3725 3732", l)
            for (i = 1; i <= 6; i++) { want[r[i]] = 1; want[l[i]] = 2 } want[5708] = 3; want[6213] = 4
            split(o, O); split(fx, X); split(fy, Y) }
    /^v / { k = nv++; if (k in want) { f = want[k]; w = (f <= 2) ? 1 / 6 : 1
            for (c = 1; c <= 3; c++) t[f, c] += w * $(c + 1) } }
    END {
      split(re " " le " " rm " " lm, Q)
      for (f = 1; f <= 4; f++) { tx[f] = ty[f] = 0
        for (c = 1; c <= 3; c++) { tx[f] += X[c] * (t[f, c] - O[c]); ty[f] += Y[c] * (t[f, c] - O[c]) } }
      eye = sqrt((tx[1] - tx[2]) ^ 2 + (ty[1] - ty[2]) ^ 2)
      for (f = 1; f <= 4; f++) {
        b = 6 * (f - 1); d = sqrt((Q[b + 1] - tx[f]) ^ 2 + (Q[b + 2] - ty[f]) ^ 2) / eye
        m = sqrt((Q[b + 4] - tx[f]) ^ 2 + (Q[b + 5] - ty[f]) ^ 2) / eye
        if (d > dw) dw = d; if (m > mw) mw = m }
      printf "%.4f %.4f\n", dw, mw }'
}
# fran_errors JSON GRID: the same for Fran against her hand-picked points (data/fran/fran.fsl,
# picked on GRID, her mesh imported at 49 x 45 about her scanner's axis, whose nodes are
# her mesh's points): each point the bilinear blend of the four samples around it.
fran_errors() {
  js=$1 grid=$2
  arr() { sed -n "s/.*\"$1\": \[\([^]]*\)\].*/\1/p" "$js" | head -n 1 | tr -d ','; }
  feat() { sed -n "s/.*\"$1\": {[^}]*\"xyz\": \[\([^]]*\)\], \"mask_xyz\": \[\([^]]*\)\].*/\1 \2/p" "$js" | tr -d ','; }
  awk -v o="$(arr origin)" -v fx="$(arr x)" -v fy="$(arr y)" \
    -v q="$(feat right_eye) $(feat left_eye) $(feat right_mouth) $(feat left_mouth)" '
    BEGIN { split(o, O); split(fx, X); split(fy, Y); split(q, Q) }
    FILENAME != ARGV[1] && /^(right|left)_(eye|mouth) / { n++; name[n] = $1; pr[n] = $2; pc[n] = $3; next }
    FILENAME == ARGV[1] && FNR == 2 { cols = $3 }
    FILENAME == ARGV[1] && FNR > 3 { k = FNR - 4; for (c = 1; c <= 3; c++) s[k, c] = $c; ok[k] = ($1 != "nan") }
    END {
      for (f = 1; f <= 4; f++) {
        g = int(pr[f]); h = int(pc[f]); a = pr[f] - g; b = pc[f] - h
        for (c = 1; c <= 3; c++) {
          i = g * cols + h
          t[c] = (1 - a) * ((1 - b) * s[i, c] + b * s[i + 1, c]) + a * ((1 - b) * s[i + cols, c] + b * s[i + cols + 1, c])
        }
        tx[f] = ty[f] = 0
        for (c = 1; c <= 3; c++) { tx[f] += X[c] * (t[c] - O[c]); ty[f] += Y[c] * (t[c] - O[c]) }
      }
      eye = sqrt((tx[1] - tx[2]) ^ 2 + (ty[1] - ty[2]) ^ 2)
      for (f = 1; f <= 4; f++) {
        b = 6 * (f - 1); d = sqrt((Q[b + 1] - tx[f]) ^ 2 + (Q[b + 2] - ty[f]) ^ 2) / eye
        m = sqrt((Q[b + 4] - tx[f]) ^ 2 + (Q[b + 5] - ty[f]) ^ 2) / eye
        if (d > dw) dw = d; if (m > mw) mw = m }
      printf "%.4f %.4f\n", dw, mw }' "$grid" data/fran/fran.fsl
}

# With points found, pinned, three corrections by default, against the true points (the
# JSON's mask_error is measured against the detected points: it cannot tell a detector
# that is off). Bounds at about twice what was measured, so that noise passes and a
# regression by half fails (measured on the code of 24 December 2026, before the detector's
# unit-free and dlib changes and the default λ's: re-measure when they change, with
# `sh tests/cli_fit.sh` and the numbers a failure prints):
#   ICT head: rms_closest 0.0109 eye distances (bound 0.02); on the merged code with dlib's
#   points (the default): found 0.028 eye distances from the true points, laterally (bound
#   0.06), the mask 0.042 (bound 0.09); rms_closest 0.0111.
#   Fran: rms_closest 0.793 mm (bound 1.6 mm); points found 0.059 (bound 0.12); the mask
#   0.054 (bound 0.11).
eye=$(json_field "$T/out" eye_distance) rms=$(json_field "$T/out" rms_closest)
set -- $(ict_errors "$T/out")
awk -v r="$rms" -v e="$eye" -v d="$1" -v m="$2" 'BEGIN { exit !(e > 0 && r / e <= 0.02 && d <= 0.06 && m <= 0.09) }' &&
  ok fit_ict_head_meets_the_targets ||
  no "fit_ict_head_meets_the_targets (rms_closest $rms, eye distance $eye; from the true points: found $1, mask $2)"
# The same with the core's geometric detector, the one libfacespline.a carries (the default
# above is dlib's where it is built). Measured on the merged code of 24 December 2026:
# points found 0.037 eye distances from the true points (bound 0.074), the mask 0.069
# (bound 0.14); with dlib, above: found 0.028 (bound 0.06), mask 0.042 (bound 0.09).
# (An accuracy bound: the sanitizer pass, which runs the geometric detector in
# test_landmark_detect and cli_landmarks, leaves this repetition of the fit to the plain pass.)
if [ -n "$FSP_SANITIZED" ]; then
  skip "fit_ict_head_with_the_geometric_detector_meets_the_targets (sanitizer pass: the plain pass's accuracy check)"
else
$FR fit data/ict/generic_neutral_mesh.obj.gz --detector geometric -o "$T/head_geo.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
set -- $(ict_errors "$T/out")
[ $rc -eq 0 ] && awk -v d="$1" -v m="$2" 'BEGIN { exit !(d > 0 && d <= 0.074 && m <= 0.14) }' &&
  ok fit_ict_head_with_the_geometric_detector_meets_the_targets ||
  no "fit_ict_head_with_the_geometric_detector_meets_the_targets (exit $rc; from the true points: found $1, mask $2)"
fi
# Fran's targets too are the plain pass's accuracy check: under the sanitizers `fit MESH`
# runs on the ICT head above, with a texture on Fran's region fits, and dlib on her grid in
# cli_landmarks and test_detect (this fit is 11 s of CPU there).
if [ -n "$FSP_SANITIZED" ]; then
  skip "fit_fran_meets_the_targets (sanitizer pass: the plain pass's accuracy check)"
  exit 0
fi
$FR fit data/fran/fran_cut.vtk --texture data/fran/fran_cut.png -o "$T/fran.fsm" --json >"$T/out" 2>"$T/err"; rc=$?
$FR import data/fran/fran_cut.vtk --axis 0 0 --rows 49 --cols 45 -o "$T/fran49.fsg" >/dev/null 2>&1
rms=$(json_field "$T/out" rms_closest)
set -- $(fran_errors "$T/out" "$T/fran49.fsg")
[ $rc -eq 0 ] && awk -v r="$rms" -v d="$1" -v m="$2" 'BEGIN { exit !(r > 0 && r <= 0.0016 && d <= 0.12 && m <= 0.11) }' &&
  ok fit_fran_meets_the_targets ||
  no "fit_fran_meets_the_targets (exit $rc, rms_closest $rms m; from her hand-picked points: found $1, mask $2)"
# ... and no sample of hers lies farther than 1 cm from the corrected surface (a control
# point her data barely decide, fitted without the smoothness term, threw one 45 mm off).
mc=$(sed -n 's/.*"rms_closest": [-0-9.e+]*, "max_closest": \([-0-9.e+]*\).*/\1/p' "$T/out" | head -n 1)
[ $rc -eq 0 ] && awk -v m="$mc" 'BEGIN { exit !(m > 0 && m <= 0.01) }' && ok fit_fran_has_no_sample_a_centimetre_off ||
  no "fit_fran_has_no_sample_a_centimetre_off (max_closest $mc m)"
exit 0
