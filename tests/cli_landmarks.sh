#!/bin/sh
# tests/cli_landmarks.sh — facerender landmarks on the synthetic face and Fran, its outputs
# (landmarks file, JSON), and bad input.
. "$(dirname "$0")/cli_lib.sh"
expect_exit() { expect_exit_out "$@"; } # NAME CODE PATTERN COMMAND...: the pattern in stderr or stdout

$FR synth -o "$T/face.fsg" --landmarks "$T/true.fsl" >/dev/null || no synth
expect_exit prints_a_landmarks_file 0 '^nose_tip ' $FR landmarks "$T/face.fsg"
# The synthetic face is in metres with a face's proportions on a flatter cylinder than a
# head's rows: given its unit (without one every length is a fraction of the head's own
# size, measured on a real head's round rows).
expect_exit writes_a_landmarks_file 0 'found.fsl (confidence' $FR landmarks "$T/face.fsg" -o "$T/found.fsl" --unit 1 --detector geometric
head -n 1 "$T/found.fsl" | grep -q '^facespline-landmarks 1$' && ok file_has_the_header || no file_has_the_header
# The synthetic face's true points (synth --landmarks) are within a sample or two.
awk 'NR == FNR { if ($1 ~ /_(eye|mouth)$/) { r[$1] = $2; c[$1] = $3 } next }
     $1 in r { d = ($2 - r[$1]) ^ 2 + ($3 - c[$1]) ^ 2; if (d > 4) bad = 1; n++ }
     END { exit !(n == 4 && !bad) }' "$T/true.fsl" "$T/found.fsl" \
  && ok found_points_are_the_synthetic_truth || no found_points_are_the_synthetic_truth
expect_exit fit_reads_the_found_points 0 '"param": "registered"' \
  $FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/found.fsl" --json

expect_exit json_has_every_member 0 '"nose_tip": {"row"' $FR landmarks "$T/face.fsg" --json --detector geometric
for m in right_eye left_eye right_mouth left_mouth; do
  grep -q "\"$m\": {\"row\": [-0-9.e+]*, \"col\": [-0-9.e+]*, \"xyz\": \[[^]]*\], \"confidence\": [0-9.e+-]*}" "$T/out" \
    && ok "json_member_$m" || no "json_member_$m"
done
if command -v python3 >/dev/null 2>&1; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); p=["right_eye","left_eye","right_mouth","left_mouth","nose_tip"]; assert d["detector"] == "geometric" and "points68" not in d; assert all(len(d[k]["xyz"]) == 3 for k in p)' "$T/out" \
    && ok json_parses || no json_parses
else
  echo "skip json_parses (no python3)"
fi

$FR import data/fran/fran_cut.vtk --axis 0 0 --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg" >/dev/null
expect_exit fran_with_colour 0 '"left_mouth"' $FR landmarks "$T/fran.fsg" --json
expect_exit fran_given_her_unit 0 'right_eye' $FR landmarks "$T/fran.fsg" --unit 1
# A width in samples beyond an int (it crashed the geometric detector, SIGSEGV): with its
# lengths taken from the head itself no scale reaches it now, a given unit far from the
# grid's does. The synthetic face is in metres; told 1e-12 m a unit, 4 mm is 3e12 of its
# samples: no face, said so, not a crash.
expect_exit unit_making_widths_beyond_an_int_is_an_error 1 "nose_tip: no convex cap" \
  $FR landmarks "$T/face.fsg" --detector geometric --unit 1e-12 -o "$T/x.fsl"

# The same head in any unit: Fran's grid (metres) scaled by 1e-12 (the scale that once
# overflowed; the default detector, dlib, normalises the grid first) and by 1e6 gives the
# same points; spans beyond 1e-100 .. 1e100 scan units are a clear error.
scale_grid() { # IN OUT FACTOR: the samples' x y z times FACTOR
  awk -v k="$3" 'NR <= 3 || NF < 3 { print; next } { $1 *= k; $2 *= k; $3 *= k; print }' OFMT='%.17g' CONVFMT='%.17g' "$1" >"$2"
}
$FR landmarks "$T/fran.fsg" >"$T/fran.lm" 2>&1
# (The sanitizer pass runs 1e-12; 1e6 is the same path again.)
scales="1e-12 1e6"; [ -n "$FSP_SANITIZED" ] && scales=1e-12
for k in $scales; do
  scale_grid "$T/fran.fsg" "$T/fran_$k.fsg" "$k"
  if $FR landmarks "$T/fran_$k.fsg" >"$T/fran_$k.lm" 2>"$T/err"; then
    # The points, to the printed 6 digits (the scaled samples differ in their last bits).
    if awk 'NR == FNR { if ($1 ~ /_(eye|mouth|tip)$/) { r[$1] = $2; c[$1] = $3 } next }
         $1 in r { d = ($2 - r[$1]) ^ 2 + ($3 - c[$1]) ^ 2; if (d > 1e-4) bad = 1; n++ }
         END { exit !(n == 5 && !bad) }' "$T/fran.lm" "$T/fran_$k.lm"; then ok "same_points_times_$k"
    else no "same_points_times_$k"; diff "$T/fran.lm" "$T/fran_$k.lm" | sed 's/^/  /'; fi
  else no "same_points_times_$k (exit $?)"; sed 's/^/  /' "$T/err"; fi
done
# A mesh in units of 1e-10 of the shipped head's centimetres (it crashed `landmarks`),
# imported: the same points as the head itself. The sanitizer pass takes the geometric
# detector, whose lengths are the ones in scan units (dlib's views are framed on the
# mask, and the plain pass and test_detect run them at every scale).
D1=""; [ -n "$FSP_SANITIZED" ] && D1="--detector geometric"
gzip -dc data/ict/generic_neutral_mesh.obj.gz |
  awk '$1 == "v" { printf "v %.9g %.9g %.9g\n", $2 * 1e-10, $3 * 1e-10, $4 * 1e-10; next } { print }' >"$T/tiny.obj"
if $FR import data/ict/generic_neutral_mesh.obj.gz $D1 -o "$T/head.fsg" >/dev/null 2>&1 &&
   $FR import "$T/tiny.obj" $D1 -o "$T/tiny.fsg" >/dev/null 2>&1 &&
   $FR landmarks "$T/head.fsg" $D1 >"$T/head.lm" 2>&1 && $FR landmarks "$T/tiny.fsg" $D1 >"$T/tiny.lm" 2>&1 &&
   [ "$(grep -v '^#' "$T/head.lm")" = "$(grep -v '^#' "$T/tiny.lm")" ]; then ok same_points_on_a_mesh_in_units_of_1e-10
else no same_points_on_a_mesh_in_units_of_1e-10; diff "$T/head.lm" "$T/tiny.lm" | sed 's/^/  /'; fi
scale_grid "$T/fran.fsg" "$T/fran_tiny.fsg" 1e-150
expect_exit units_out_of_range_is_an_error 1 "xyz: the samples span .* outside 1e-100 to 1e+100" $FR landmarks "$T/fran_tiny.fsg"
# The span is the samples' rms distance from their centroid, the same for either detector:
# the printed figure against the same measure taken here from the file.
want=$(awk 'BEGIN { n = 0 } NR <= 3 || NF < 3 || $1 == "nan" { next } { x[n] = $1; y[n] = $2; z[n] = $3; cx += $1; cy += $2; cz += $3; n++ }
  END { cx /= n; cy /= n; cz /= n; for (i = 0; i < n; i++) s += (x[i] - cx) ^ 2 + (y[i] - cy) ^ 2 + (z[i] - cz) ^ 2
        printf "%.5g", sqrt(s / n) }' "$T/fran.fsg")
got=$($FR landmarks "$T/fran_tiny.fsg" --detector geometric 2>&1 | sed -n 's/.*the samples span \([^ ]*\) scan units.*/\1/p')
awk -v g="$got" -v w="$want" 'BEGIN { exit !(g != "" && g / 1e-150 / w > 0.9999 && g / 1e-150 / w < 1.0001) }' \
  && ok span_is_the_rms_distance_from_the_centroid || no "span_is_the_rms_distance_from_the_centroid (printed $got, want $want e-150)"
# A mesh in units of 1e-300 is refused for its size before the head frame is looked for
# (a cube of half-side 1e-300: rms distance sqrt 3 e-300), and an OBJ coordinate beyond the
# scanner's range names its line.
printf 'v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n' >"$T/cube.obj"
printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 7 3\nf 4 8 7\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n' >>"$T/cube.obj"
awk '$1 == "v" { printf "v %.9g %.9g %.9g\n", $2 * 1e-300, $3 * 1e-300, $4 * 1e-300; next } { print }' "$T/cube.obj" >"$T/cube300.obj"
expect_exit mesh_units_out_of_range_is_an_error 1 "cube300.obj: xyz: the vertices span 1.73205e-300 mesh units, outside 1e-100 to 1e+100" \
  $FR import "$T/cube300.obj" -o "$T/cube300.fsg"
# fit MESH on a non-face: refused by the detector, naming --landmarks, no mask and no
# temporary file left (fit opens its output only after the points and the fit, so the
# check fails only if that order changes: mutation fit-opens-the-mask-before-the-points)
# (The sanitizer pass takes the geometric detector: the refusal and what follows it are the
# tool's either way, and dlib's refusal of a non-face, 7 s of CPU there, runs on the plane.)
mkdir "$T/cubefit" && cp "$T/cube.obj" "$T/cubefit/"
expect fit_mesh_refuses_a_cube 1 "the characteristic points were not found.*--landmarks" "$T/cubefit/cube.fsm" \
  $FR fit "$T/cubefit/cube.obj" $D1 -o "$T/cubefit/cube.fsm"
no_temp fit_mesh_refusal_leaves_no_temporary "$T/cubefit"
awk 'NR == 3 { $3 = "2e150" } { print }' "$T/cube.obj" >"$T/cube150.obj"
expect_exit obj_coordinate_out_of_range_names_its_line 1 "cube150.obj:3: v: coordinate 2e+150 is beyond the scanner's range" \
  $FR import "$T/cube150.obj" -o "$T/cube150.fsg"
awk 'BEGIN { print "facespline-grid 1"; print "size 10 10";
             for (r = 0; r < 10; r++) for (c = 0; c < 10; c++) print 0.1 * sin(c / 3), -0.03 * r, 0.1 * cos(c / 3) }' >"$T/coarse.fsg"
expect_exit too_coarse_spacing_is_an_error 1 "spacing" $FR landmarks "$T/coarse.fsg" --detector geometric

# Bad input: a flat plane has no face, an unreadable file, bad options.
awk 'BEGIN { print "facespline-grid 1"; print "size 40 40";
             for (r = 0; r < 40; r++) for (c = 0; c < 40; c++) print 0.002 * c, -0.002 * r, 0.1 }' >"$T/flat.fsg"
expect_exit flat_plane_is_no_face 1 "nose_tip" $FR landmarks "$T/flat.fsg" -o "$T/x.fsl" --detector geometric
expect_exit flat_plane_is_no_face_to_any_detector 1 "for fit --landmarks FILE.fsl" $FR landmarks "$T/flat.fsg" -o "$T/x.fsl"
# landmarks has no --landmarks: the hint names fit's, never "give them with --landmarks"
! grep -q 'give them with --landmarks' "$T/err" && ok no_face_hint_names_an_option_of_fit || no no_face_hint_names_an_option_of_fit
[ ! -e "$T/x.fsl" ] && ok failed_run_leaves_no_output || no failed_run_leaves_no_output
awk 'BEGIN { print "facespline-grid 1"; print "size 6 6"; for (i = 0; i < 36; i++) print i, i % 6, 0 }' >"$T/tiny.fsg"
expect_exit tiny_grid_is_too_small 1 "too small" $FR landmarks "$T/tiny.fsg"
expect_exit missing_file 1 "nothere.fsg" $FR landmarks "$T/nothere.fsg"
expect_exit no_scan_is_usage 2 "usage" $FR landmarks
expect_exit unknown_option_is_usage 2 "unknown option" $FR landmarks "$T/face.fsg" --bogus
expect_exit bad_unit_is_usage 2 "--unit" $FR landmarks "$T/face.fsg" --unit -3
expect_exit two_scans_is_usage 2 "unexpected" $FR landmarks "$T/face.fsg" "$T/face.fsg"
expect_exit help 0 "usage: facerender landmarks" $FR landmarks --help
expect_exit help_names_the_detectors 0 "--detector" $FR landmarks --help
expect_exit bad_detector_is_usage 2 "not dlib, geometric or auto" $FR landmarks "$T/face.fsg" --detector magic

# ---- the trained detector (dlib) ----
if ! $FR landmarks --help | grep -q 'dlib when its model is installed'; then
  echo "skip dlib_json (this facerender has no dlib)"
  $FR landmarks "$T/face.fsg" --json >"$T/j" 2>"$T/e" && grep -q '"detector": "geometric"' "$T/j" \
    && ok no_dlib_json_says_geometric || no no_dlib_json_says_geometric
  expect_exit no_dlib_refuses_dlib 1 "built without dlib" $FR landmarks "$T/face.fsg" --detector dlib
  exit 0
fi
if [ ! -r "${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}" ]; then
  echo "skip dlib_json (libdlib-data: the 68-point model is not installed)"
  exit 0
fi
# A mesh that does not read is refused before the model starts to load (the stage marks
# of FACERENDER_TIMES); one that reads (a lone triangle, refused later) starts it.
printf 'v 1 2\nf 1 2 3\n' >"$T/short.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$T/tri.obj"
FACERENDER_TIMES=1 $FR fit "$T/short.obj" -o "$T/short.fsm" 2>"$T/short.err"
st=$?
FACERENDER_TIMES=1 $FR fit "$T/tri.obj" -o "$T/tri.fsm" 2>"$T/tri.err"
if [ $st -eq 1 ] && grep -q "short.obj:1: v:" "$T/short.err" && ! grep -q "model: load starts" "$T/short.err" &&
  grep -q "model: load starts" "$T/tri.err"; then
  ok unreadable_mesh_is_refused_before_the_model_loads
else
  no unreadable_mesh_is_refused_before_the_model_loads
fi
# The sanitizer pass runs these on Fran's 49 x 45 grid, imported above: the same dlib path
# without the ICT head's import (the plain pass runs them on the ICT head).
G=$T/fran.fsg
M=data/ict/generic_neutral_mesh.obj.gz
if [ -z "$FSP_SANITIZED" ]; then
  G=$T/ict.fsg
  $FR import data/ict/generic_neutral_mesh.obj.gz -o "$G" --rows 120 --cols 120 >/dev/null || no import_ict
fi
expect_exit dlib_json 0 '"detector": "dlib"' $FR landmarks "$G" --json --overlay "$T/ov.png"
if command -v python3 >/dev/null 2>&1; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); p=d["points68"]; assert len(p) == 68 and all(len(q) == 5 for q in p); assert len(d["confidence68"]) == 68 and all(0 <= c <= 1 for c in d["confidence68"]); assert d["score"] >= 0.4; assert abs(d["right_mouth"]["row"] - p[48][0]) < 1e-4 and abs(d["left_mouth"]["col"] - p[54][1]) < 1e-4; assert d["right_eye"]["col"] < d["left_eye"]["col"]' "$T/out" \
    && ok dlib_json_has_68_points_in_ibug_order || no dlib_json_has_68_points_in_ibug_order
  # The five points from the 68 as the markup defines them: each eye centre the mean of its
  # six lid points (36-41 the subject's right, 42-47), the mouth corners 48 and 54, the nose
  # tip 30, in (row, col), to the printed digits.
  python3 -c 'import json,sys
d = json.load(open(sys.argv[1])); p = d["points68"]
mean = lambda a, b, i: sum(q[i] for q in p[a:b + 1]) / (b - a + 1)
for k, (a, b) in {"right_eye": (36, 41), "left_eye": (42, 47), "right_mouth": (48, 48), "left_mouth": (54, 54), "nose_tip": (30, 30)}.items():
    for i, rc in enumerate(("row", "col")):
        assert abs(d[k][rc] - mean(a, b, i)) < 1e-3, (k, rc, d[k][rc], mean(a, b, i))' "$T/out" \
    && ok dlib_five_points_are_the_markups_means || no dlib_five_points_are_the_markups_means
fi
$FR fit "$G" -o "$T/ict.fsm" --param pinned --json >"$T/fit.json" 2>"$T/err" || no fit_pinned_on_found_points
grep -q '"detector": "dlib", "confidence": \[' "$T/fit.json" && grep -q '"points68": \[\[' "$T/fit.json" \
  && ok fit_json_reports_the_detector_and_68_points || no fit_json_reports_the_detector_and_68_points
head -c 8 "$T/ov.png" | od -An -c | grep -q 'P   N   G' && ok overlay_is_a_png || no overlay_is_a_png
# The flat plane, told to use dlib: refused, naming what was tried and --landmarks.
expect_exit dlib_refuses_a_plane 1 "detector dlib: dlib found no face" $FR landmarks "$T/flat.fsg" --detector dlib -o "$T/y.fsl"
[ ! -e "$T/y.fsl" ] && ok dlib_refusal_leaves_no_output || no dlib_refusal_leaves_no_output
# A face dlib finds but scores under TOOL_DLIB_MIN_SCORE (0.4): the ICT head's grid with the
# subject's left half of the face missing scores about 0.24 (0.49 with 2 more columns
# kept, 0.02 with the top half missing instead): refused, naming dlib, the score and
# --landmarks, nothing written.
if [ -z "$FSP_SANITIZED" ]; then
  awk 'NR == 2 { cols = $3 } NR <= 3 { print; next } { i = NR - 4; if (i % cols >= cols / 2) print "nan"; else print }' \
    "$G" >"$T/half.fsg"
  expect dlib_refuses_a_low_score 1 "detector dlib: dlib's best face in [0-9]* views scores 0\\.[0-3][0-9], under the 0\\.40 it takes.*--landmarks" \
    "$T/half.fsl" $FR landmarks "$T/half.fsg" --detector dlib -o "$T/half.fsl"
  sc=$(sed -n "s/.*views scores \([0-9.]*\),.*/\1/p" "$T/err")
  awk -v s="$sc" 'BEGIN { exit !(s > 0 && s < 0.4) }' && ok low_score_lies_between_0_and_the_threshold \
    || no "low_score_lies_between_0_and_the_threshold (score '$sc')"
  # --refine-points moves the points of the features it names on the surface
  # (fsp_landmarks_refine) and only those: against the default run, the named ones
  # moved, every other point and the 68 as they were.
  $FR landmarks "$G" --json >"$T/r_default.json" 2>/dev/null
  for r in eyes mouth nose all; do
    if $FR landmarks "$G" --json --refine-points $r >"$T/r_$r.json" 2>"$T/err" && command -v python3 >/dev/null 2>&1; then
      python3 -c 'import json,sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2])); which = sys.argv[3]
names = {"eyes": ["right_eye", "left_eye"], "mouth": ["right_mouth", "left_mouth"], "nose": ["nose_tip"]}
moved = sum(names.values(), []) if which == "all" else names[which]
for k in ["right_eye", "left_eye", "right_mouth", "left_mouth", "nose_tip"]:
    same = (a[k]["row"], a[k]["col"]) == (b[k]["row"], b[k]["col"])
    assert same != (k in moved), k
assert a["points68"] == b["points68"]' "$T/r_default.json" "$T/r_$r.json" $r \
        && ok "refine_points_${r}_moves_those_points_only" || no "refine_points_${r}_moves_those_points_only"
    else
      no "refine_points_${r}_runs"; sed 's/^/  /' "$T/err"
    fi
  done
else
  skip dlib_refuses_a_low_score "(the sanitizer pass has no ICT grid)"
  skip refine_points_moves_those_points_only "(the sanitizer pass has no ICT grid)"
fi
for c in "landmarks $G" "import $M -o $T/r.fsg" "fit $M -o $T/r.fsm" "au learn --neutral $M --shape 1=$M -o $T/r.fau"; do
  expect_exit "refine_points_bad_word_is_usage_for_${c%% *}" 2 "--refine-points: 'ear' is not none, eyes, mouth, nose or all" \
    $FR $c --refine-points ear
done
# A model file that is missing or not a model: named, exit 1.
expect_exit missing_model_is_named 1 "none.dat: the 68-point shape model cannot be opened" env FSP_DLIB_MODEL="$T/none.dat" \
  $FR landmarks "$G" --detector dlib
printf 'not a model' >"$T/bad.dat"
expect_exit corrupt_model_is_named 1 "bad.dat: not a dlib shape predictor model" env FSP_DLIB_MODEL="$T/bad.dat" \
  $FR landmarks "$G" --detector dlib
# A model with a NaN or a magnitude no model has (tools/data/tiny_dlib_model.py's variants):
# the file, the value's place and byte and the value named; the tiny model itself reads
# (its 2 points are not 68).
if command -v python3 >/dev/null 2>&1; then
  python3 tools/data/tiny_dlib_model.py >"$T/tiny.dat"
  expect_exit tiny_model_reads 1 "tiny.dat: a shape model of 2 points, not 68" env FSP_DLIB_MODEL="$T/tiny.dat" \
    $FR landmarks "$G" --detector dlib
  python3 tools/data/tiny_dlib_model.py leaf=nan >"$T/nan.dat"
  expect_exit nan_leaf_model_is_named 1 \
    "nan.dat: a dlib shape predictor model with a value no model has: cascade 1 of 1, tree 1 of 1, leaf 1 of 2, value 1 of 4 (at byte 42) is nan" \
    env FSP_DLIB_MODEL="$T/nan.dat" $FR landmarks "$G" --detector dlib
  python3 tools/data/tiny_dlib_model.py mean=1e38 >"$T/huge.dat"
  expect_exit huge_mean_model_is_named 1 \
    "huge.dat: a dlib shape predictor model with a value no model has: the mean shape's value 1 of 4 (point 1's x, at byte 6) is 1e+38" \
    env FSP_DLIB_MODEL="$T/huge.dat" $FR landmarks "$G" --detector dlib
else
  for c in tiny_model_reads nan_leaf_model_is_named huge_mean_model_is_named; do skip $c "(no python3 to write the model)"; done
fi
# auto without a usable model: the geometric detector, and the JSON and stderr say why
FSP_DLIB_MODEL=$T/none.dat $FR landmarks "$G" --json >"$T/j" 2>"$T/e" && grep -q '"detector": "geometric"' "$T/j" \
  && grep -q '"note": "auto: dlib' "$T/j" && ok auto_without_model_is_geometric_and_says_so || no auto_without_model_is_geometric_and_says_so
grep -q "warning: --detector auto: dlib's model is not available (.*none.dat" "$T/e" \
  && ok auto_without_model_warns_on_stderr || no auto_without_model_warns_on_stderr
# once a run: fit MESH detects twice (the import's coarse grid, then the grid it fits) and
# still warns once, and it fits with the geometric detector (exit 0)
FSP_DLIB_MODEL=$T/none.dat $FR fit data/fran/fran_cut.vtk --rows 64 --cols 64 --refine none --quiet \
  -o "$T/once.fsm" >/dev/null 2>"$T/e"; rc=$?
n=$(grep -c "warning: --detector auto" "$T/e")
[ $rc -eq 0 ] && [ "$n" = 1 ] && ok auto_without_model_warns_once_a_run ||
  { no "auto_without_model_warns_once_a_run (exit $rc, $n warnings)"; sed 's/^/  /' "$T/e"; }

# ---- fit MESH's threads ----
# The model's load, the views' renderer and the fit's error run work on threads of their
# own beside the main one; held to one core (every thread's work in turn, in another
# order) the mask and the report are the same (the fit's ms aside). The run on one core
# prints the stage times too (they go to stderr: the report is the same without them).
M=data/ict/generic_neutral_mesh.obj.gz
FIT="fit $M --rows 100 --cols 100"
$FR $FIT -o "$T/m2.fsm" >"$T/m2.txt" 2>"$T/m2.err" || no fit_mesh_runs
ONE=""; command -v taskset >/dev/null 2>&1 && ONE="taskset -c 0"
if FACERENDER_TIMES=1 $ONE $FR $FIT -o "$T/m1.fsm" >"$T/m1.txt" 2>"$T/m1.err"; then
  if [ -n "$ONE" ]; then
    grep -v '^ms ' "$T/m1.txt" >"$T/m1.rep"
    grep -v '^ms ' "$T/m2.txt" >"$T/m2.rep"
    cmp -s "$T/m1.fsm" "$T/m2.fsm" && cmp -s "$T/m1.rep" "$T/m2.rep" && grep -q '^rms_closest' "$T/m1.rep" \
      && ok fit_mesh_on_one_core_gives_the_same_mask_and_report || no fit_mesh_on_one_core_gives_the_same_mask_and_report
  else
    skip fit_mesh_on_one_core_gives_the_same_mask_and_report "(no taskset)"
  fi
else
  no fit_mesh_on_one_core_runs; sed 's/^/  /' "$T/m1.err"
fi
# The stage times only when asked for: each stage once, the model read once.
! grep -q '^time: ' "$T/m2.err" && ok stage_times_only_when_asked || no stage_times_only_when_asked
[ "$(grep -c '^time: model: reading the file' "$T/m1.err")" = 1 ] && grep -q '^time: import: head frame ' "$T/m1.err" \
  && grep -q '^time: fit: written ' "$T/m1.err" && cmp -s "$T/m2.fsm" "$T/m1.fsm" \
  && ok stage_times_name_the_stages || no stage_times_name_the_stages
# fit MESH --refine-points eyes: the eyes it pins moved, the mouth corners (and so the face
# window, placed from dlib's own points) as they were. (Which points move is the plain
# pass's check: under the sanitizers fsp_landmarks_refine runs in test_landmark_detect's
# refine_rejects_bad_seeds, and these would be two more fits of 8 s of CPU each.)
if [ -n "$FSP_SANITIZED" ]; then
  skip fit_mesh_refine_points_eyes_moves_the_eyes_only "(the plain pass's check)"
elif command -v python3 >/dev/null 2>&1 && $FR $FIT -o "$T/r0.fsm" --json >"$T/r0.json" 2>/dev/null &&
   $FR $FIT -o "$T/r1.fsm" --json --refine-points eyes >"$T/r1.json" 2>/dev/null; then
  python3 -c 'import json,sys
a = json.load(open(sys.argv[1]))["landmarks"]; b = json.load(open(sys.argv[2]))["landmarks"]
rc = lambda d, k: (d[k]["row"], d[k]["col"])
assert rc(a, "right_eye") != rc(b, "right_eye") and rc(a, "left_eye") != rc(b, "left_eye")
assert rc(a, "right_mouth") == rc(b, "right_mouth") and rc(a, "left_mouth") == rc(b, "left_mouth")' "$T/r0.json" "$T/r1.json" \
    && ok fit_mesh_refine_points_eyes_moves_the_eyes_only || no fit_mesh_refine_points_eyes_moves_the_eyes_only
else
  no fit_mesh_refine_points_runs
fi
# A missing or broken model while the mesh is read and scanned: named, exit 1, no mask.
expect fit_mesh_missing_model_is_named 1 "none.dat: the 68-point shape model cannot be opened" "$T/n.fsm" \
  env FSP_DLIB_MODEL="$T/none.dat" $FR $FIT -o "$T/n.fsm" --detector dlib
expect fit_mesh_corrupt_model_is_named 1 "bad.dat: not a dlib shape predictor model" "$T/c.fsm" \
  env FSP_DLIB_MODEL="$T/bad.dat" $FR $FIT -o "$T/c.fsm" --detector dlib
exit 0
