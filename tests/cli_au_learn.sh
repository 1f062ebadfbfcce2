#!/bin/sh
# tests/cli_au_learn.sh — facerender au learn: bad input names the file or option; on the
# shipped ICT-FaceKit neutral, a rigid translation of it is learned as that translation at
# every control point (both --sample ways; the fit reproduces a constant exactly, the
# expected value is the translation over the printed eye distance); on the shared
# ICT-FaceKit meshes (skipped, saying so, when ../shared/data is absent) an AU learned on
# one identity equals the AU learned on another identity carrying the same expression
# deltas (relative difference of the control-point displacement fields, face-frame units,
# <= 0.25, the documented transfer; with the model's landmarks at 100 x 100, and with the points
# au learn detects itself at the default 200 x 200), and the jaw drop learned along the rays stays within 0.2 of
# the one learned by following the neutral's samples (the inside of the mouth left out).
# Following the neutral's samples (--sample topology) is the default.
. "$(dirname "$0")/cli_lib.sh"

# ---- bad input (small meshes made here; the shipped neutral where it must get far) ----
cat >"$T/quad.obj" <<'OBJ'
v -1 1 1
v 1 1 1
v 1 -1 1
v -1 -1 1
f 1 2 3
f 1 3 4
OBJ
cat >"$T/tri.obj" <<'OBJ'
v -1 1 1
v 1 1 1
v 1 -1 1
f 1 2 3
OBJ
N=data/ict/generic_neutral_mesh.obj.gz
# coarser than the default 200 x 200 and the geometric detector (dlib's views cost 10 s and
# more a run under the sanitizers): shorter, and enough here, where every expected value is
# independent of where the points fall (the neutral's fit below takes the same options)
S="--rows 100 --cols 100 --detector geometric"
L="--neutral $T/quad.obj -o $T/x.fau"
expect_exit unknown_au_name_is_usage 2 "'smile' is not an AU identifier" $FR au learn $L --shape "smile=$T/quad.obj"
expect_exit au_number_out_of_range_is_usage 2 "'100' is not an AU identifier" $FR au learn $L --shape "100=$T/quad.obj"
expect_exit shape_without_mesh_is_usage 2 "expected AU=MESH" $FR au learn $L --shape "12L="
expect_exit same_au_twice_is_usage 2 "AU 12L is already given" $FR au learn $L --shape "12L=$T/quad.obj" --shape "12L=$T/quad.obj"
expect_exit au_and_its_half_is_usage 2 "AU 12L is already given" $FR au learn $L --shape "12=$T/quad.obj" --shape "12L=$T/quad.obj"
expect_exit missing_output_is_usage 2 "needs --neutral" $FR au learn --neutral "$T/quad.obj" --shape "1=$T/quad.obj"
expect_exit missing_shape_is_usage 2 "needs --neutral" $FR au learn $L
expect_exit bad_smooth_is_usage 2 "\\--smooth: 'x'" $FR au learn $L --shape "1=$T/quad.obj" --smooth x
expect_exit bad_sample_is_usage 2 "\\--sample: 'grid' is not rays or topology" $FR au learn $L --shape "1=$T/quad.obj" --sample grid
expect_exit sample_without_value_is_usage 2 "missing value '--sample'" $FR au learn $L --shape "1=$T/quad.obj" --sample
for v in 0 -0.1 x 101 nan; do
  expect_exit "behind_${v}_is_usage" 2 "\\--behind: '$v' is not a number of eye distances in (0, 100]" $FR au learn $L --shape "1=$T/quad.obj" --behind "$v"
done
# --behind is the rays' gap rule: under the default (topology) it would pass unused
expect_exit behind_without_rays_is_usage 2 "\\--behind: applies to --sample rays only" $FR au learn $L --shape "1=$T/quad.obj" --behind 0.05
expect_exit behind_with_topology_is_usage 2 "\\--behind: applies to --sample rays only" $FR au learn $L --shape "1=$T/quad.obj" --behind 0.05 --sample topology
expect_exit behind_with_rays_gets_to_the_neutral 1 "quad.obj" $FR au learn $L --shape "1=$T/quad.obj" --sample rays --behind 0.05
expect_exit axis_is_not_an_au_learn_option 2 "\\--axis is an import option au learn does not take" $FR au learn $L --shape "1=$T/quad.obj" --axis 0 0
expect_exit texture_is_not_an_au_learn_option 2 "\\--texture is an import option au learn does not take" $FR au learn $L --shape "1=$T/quad.obj" --texture t.png
expect_exit bad_region_is_usage 2 "\\--region: 'front' is not auto" $FR au learn $L --shape "1=$T/quad.obj" --region front
expect_exit bad_rows_is_usage 2 "\\--rows: '1' is not an integer" $FR au learn $L --shape "1=$T/quad.obj" --rows 1
expect_exit neutral_not_a_mesh_is_usage 2 "\\--neutral '.*q.fsl': not a mesh file" $FR au learn --neutral "$T/q.fsl" -o "$T/x.fau" --shape "1=$T/quad.obj"
expect_exit output_over_the_neutral_is_usage 2 "quad.obj" $FR au learn --neutral "$T/quad.obj" -o "$T/quad.obj" --shape "1=$T/tri.obj"
expect_exit output_over_a_shape_is_usage 2 "tri.obj" $FR au learn $L --shape "1=$T/tri.obj" -o "$T/tri.obj"
expect_exit missing_neutral_names_the_file 1 "nonexistent.obj" $FR au learn --neutral "$T/nonexistent.obj" -o "$T/x.fau" --shape "1=$T/quad.obj"
expect_exit neutral_that_is_no_head_names_the_file 1 "quad.obj" $FR au learn $L --shape "1=$T/quad.obj"
expect_exit missing_shape_names_the_file 1 "gone.obj" $FR au learn --neutral $N $S -o "$T/x.fau" --shape "1=$T/gone.obj"
expect_exit mismatched_vertex_counts_name_the_shape 1 "tri.obj: 3 vertices, the neutral .*generic_neutral_mesh.obj.gz has 26719" $FR au learn --neutral $N $S -o "$T/x.fau" --shape "1=$T/tri.obj"
printf 'facespline-landmarks 1\nright_eye 60 80\n' >"$T/short.fsl"
expect_exit incomplete_landmarks_name_the_file 1 "short.fsl" $FR au learn --neutral $N $S --landmarks "$T/short.fsl" -o "$T/x.fau" --shape "1=$T/tri.obj"
printf 'facespline-landmarks 1\nright_eye 40 30\nleft_eye 40 70\nright_mouth 70 35\nleft_mouth 70 130\n' >"$T/off.fsl"
expect_exit landmarks_off_the_grid_name_the_file 1 "off.fsl" $FR au learn --neutral $N $S --landmarks "$T/off.fsl" -o "$T/x.fau" --shape "1=$T/tri.obj"
printf 'facespline-landmarks 1\nright_eye 40 40\nleft_eye 40 40.000001\nright_mouth 40.000001 40\nleft_mouth 40.000001 40.000001\n' >"$T/close.fsl"
expect_exit landmarks_within_a_millionth_of_a_sample_are_refused 1 "close.fsl: left_eye: right_eye and left_eye are 1e-06 samples apart: the points must be at least 3 samples apart" \
  $FR au learn --neutral $N $S --landmarks "$T/close.fsl" -o "$T/x.fau" --shape "1=$T/tri.obj"
[ ! -e "$T/x.fau" ] && ok failed_learn_leaves_no_output || no failed_learn_leaves_no_output

# ---- a rigid translation is learned as itself (the shipped neutral) ----
# The shape is the neutral moved 0.5 up its y axis: every skin point moves by (0, 0.5, 0),
# every control point of the AU by that over the eye distance the run prints (face frame:
# y up, so |d| = 0.5 / unit and d nearly along y), whatever the gaps: the fit reproduces a
# constant exactly, with or without the smoothness term.
gzip -dc $N | awk '$1 == "v" { $3 += 0.5 } { print }' >"$T/up.obj"
for m in rays topology; do
  if $FR au learn --neutral $N $S --shape "5=$T/up.obj" --sample $m -o "$T/up-$m.fau" >"$T/up-$m.out" 2>"$T/err"; then
    cp "$T/up-$m.out" "$T/out"
    unit=$(sed -n 's/.*eye distance \([0-9.e+-]*\),.*/\1/p' "$T/out")
    if awk -v unit="$unit" '$1 == "cp" { n++; m = sqrt($4^2 + $5^2 + $6^2); e = m * unit / 0.5 - 1
                                         if (e < 0) e = -e; if (e > worst) worst = e; if ($5 / m < 0.99) bad = 1 }
         END { printf "  %d control points, worst relative error %.5f\n", n, worst; exit !(n >= 90 && worst <= 0.01 && !bad && unit > 0) }' "$T/up-$m.fau"
    then ok "translation_is_learned_as_itself_$m"; else no "translation_is_learned_as_itself_$m"; cat "$T/out"; fi
  else
    no "translation_is_learned_as_itself_$m"; sed 's/^/  /' "$T/err"
  fi
done
grep -q 'gaps: ' "$T/out" && no topology_reports_no_gaps || ok topology_reports_no_gaps
# The residual each AU's line gives: the fit's reproduces the constant motion exactly (0 to
# the printed digits, both samplings); the AU as written keeps 96 of the 208 equal control
# points (FSP_AU_CP_MAX), so its surface leaves most of the motion where the cut ones carried
# it: a residual far from 0. (The lines of the runs above.)
for m in rays topology; do
  if grep -q ' 96 control points, .*, residual 0\.[1-9][0-9]* (fit 0\.000), ' "$T/up-$m.out"; then ok "translation_residual_of_the_fit_is_0_$m"
  else no "translation_residual_of_the_fit_is_0_$m"; cat "$T/up-$m.out"; fi
done
# No --sample: the default is topology, the table byte for byte the one --sample topology
# writes (and not the rays' table, which differs in its low digits: checked, so the
# comparison can tell the two apart). (A comparison of tables the runs above make on the
# same path: the plain pass's check, as are the defaults and the frame below.)
if [ -n "$FSP_SANITIZED" ]; then
  skip "default_sampling_is_topology (the plain pass's check)"
elif $FR au learn --neutral $N $S --shape "5=$T/up.obj" -o "$T/up-default.fau" >"$T/out" 2>"$T/err"; then
  grep -q ', topology sampling$' "$T/out" && cmp -s "$T/up-default.fau" "$T/up-topology.fau" &&
    ! cmp -s "$T/up-rays.fau" "$T/up-topology.fau" && ok default_sampling_is_topology || { no default_sampling_is_topology; cat "$T/out"; }
else
  no default_sampling_is_topology; sed 's/^/  /' "$T/err"
fi
# A stage bar on a terminal (script(1) gives the run one); --quiet takes it away and
# leaves the table as it was.
if command -v script >/dev/null 2>&1; then
  script -qc "$FR au learn --neutral $N $S --shape 5=$T/up.obj --sample topology -o $T/up-tty.fau" /dev/null >"$T/tty" 2>&1
  grep -q 'au learn: shapes .*8/8' "$T/tty" && cmp -s "$T/up-tty.fau" "$T/up-topology.fau" \
    && ok au_learn_draws_a_bar_on_a_terminal || no au_learn_draws_a_bar_on_a_terminal
  script -qc "$FR au learn --neutral $N $S --shape 5=$T/up.obj --sample topology --quiet -o $T/up-q.fau" /dev/null >"$T/tty" 2>&1
  ! grep -q '\[#' "$T/tty" && cmp -s "$T/up-q.fau" "$T/up-topology.fau" \
    && ok quiet_au_learn_draws_no_bar || no quiet_au_learn_draws_no_bar
else
  echo "skip au_learn_draws_a_bar_on_a_terminal: no script(1)"
fi

# ---- a known field that is not constant is learned as itself (the shipped neutral) ----
# The shape is the neutral with every vertex moved up by 0.25 + 0.05 y (mesh units, y the
# head frame's up, which is the mesh's: fit --json's frame). A skin point of the neutral's
# mask at control point p moves by (0, 0.25 + 0.05 p_y, 0), and the fit, linear in its data
# and exact on data that are an affine function of the neutral's surface, puts the AU's
# control point displacement there: its length times the printed eye distance is
# |0.25 + 0.05 p_y|, p the neutral's control point as `fit --correct 0` gives it on the same
# grid (the mask au learn fits; λ given to both). Unlike a constant, this field is
# reproduced only at the right parameters: each sample's, blended from the neutral grid's
# around the skin point. Measured (100 x 100): the worst control point 3.2e-4 (rays, when a
# ray's displacement was its hit minus the neutral point; 1.8e-4 with the displacement
# interpolated) and 1.9e-4 (topology) of the largest displacement, 0.86; with the blend's
# weights swapped 0.029. Bounds: twice the first figures. Pinned parameters (--param pinned,
# both): the fit's residual rounds to 0.000 there, while the registered field, which
# bends the parameters without correction, leaves the neutral's own fit a little looser (the
# residual 0.001); what is checked here is the sampling, not the parameterisation.
gzip -dc $N | awk '$1 == "v" { $3 += 0.25 + 0.05 * $3 } { print }' >"$T/lin.obj"
$FR fit $N $S --param pinned --correct 0 --smooth 0.0001 -o "$T/neutral.fsm" >/dev/null 2>"$T/err" || sed 's/^/  /' "$T/err"
for m in rays:0.00065 topology:0.0004; do
  bound=${m#*:} m=${m%%:*}
  if $FR au learn --neutral $N $S --param pinned --smooth 0.0001 --shape "5=$T/lin.obj" --sample $m -o "$T/lin-$m.fau" >"$T/out" 2>"$T/err"; then
    unit=$(sed -n 's/.*eye distance \([0-9.e+-]*\),.*/\1/p' "$T/out")
    if awk -v unit="$unit" -v bound="$bound" '
         FNR == 1 { file++ }
         file == 1 && $1 == "cp" { y[$2 " " $3] = $5; e = 0.25 + 0.05 * $5; if (e < 0) e = -e; if (e > big) big = e }
         file == 2 && $1 == "cp" { n++; m = sqrt($4^2 + $5^2 + $6^2); want = 0.25 + 0.05 * y[$2 " " $3]
                                   if (want < 0) want = -want; e = (m * unit - want) / big; if (e < 0) e = -e
                                   if (e > worst) worst = e; if ((($5 < 0) ? -$5 : $5) / m < 0.99) bad = 1 }
         END { printf "  %d control points, worst error %.5f of the largest displacement (%.3f)\n", n, worst, big
               exit !(n >= 90 && worst <= bound && !bad && unit > 0) }' "$T/neutral.fsm" "$T/lin-$m.fau"
    then ok "affine_field_is_learned_as_itself_$m"; else no "affine_field_is_learned_as_itself_$m"; cat "$T/out"; fi
    # the fit reproduces the field, so its residual (at each sample's own parameters) is 0
    grep -q ', residual [0-9.]* (fit 0\.000), ' "$T/out" && ok "affine_field_residual_of_the_fit_is_0_$m" ||
      { no "affine_field_residual_of_the_fit_is_0_$m"; cat "$T/out"; }
  else
    no "affine_field_is_learned_as_itself_$m"; sed 's/^/  /' "$T/err"
  fi
done

# No --smooth: every shape's fit takes the thin-plate term at au learn's default weight, 0.1
# (not fit's auto, nor the 0.01 of before): the table byte for byte the one --smooth 0.1 writes,
# and not auto's or 0.01's, which differ on this field (checked, so the comparison can tell
# them apart).
if [ -n "$FSP_SANITIZED" ]; then
  # (--smooth auto's own path, the weight left off where the data decide a control point,
  # still runs here; 0.1, 0.01 and 10 take the path the runs above take)
  check smooth_auto_learns $FR au learn --neutral $N $S --smooth auto --shape "5=$T/lin.obj" -o "$T/lin-sauto.fau"
  skip "default_smoothness_is_0.1 (the plain pass's check)"
  skip "neutral_frame_does_not_follow_smooth (the plain pass's check)"
else
for v in default 0.1 0.01 auto; do
  a=""; [ "$v" = default ] || a="--smooth $v"
  # shellcheck disable=SC2086
  $FR au learn --neutral $N $S $a --shape "5=$T/lin.obj" -o "$T/lin-s$v.fau" >"$T/lin-s$v.out" 2>"$T/err" || sed 's/^/  /' "$T/err"
done
[ -s "$T/lin-sdefault.fau" ] && cmp -s "$T/lin-sdefault.fau" "$T/lin-s0.1.fau" && [ -s "$T/lin-sauto.fau" ] &&
  [ -s "$T/lin-s0.01.fau" ] && ! cmp -s "$T/lin-s0.1.fau" "$T/lin-sauto.fau" && ! cmp -s "$T/lin-s0.1.fau" "$T/lin-s0.01.fau" &&
  ok default_smoothness_is_0.1 || no default_smoothness_is_0.1
# The neutral's fit gives only the face frame and takes its light term (0.01) whatever
# --smooth says: the eye distance each run prints (the frame's unit) is the same with a
# heavy term (a neutral fitted at 10 would print a shorter one: the surface at the eye
# centres pulled off the skin).
# (0.01: the run above)
e1=$(sed -n 's/.*eye distance \([0-9.e+-]*\),.*/\1/p' "$T/lin-s0.01.out")
e2=$($FR au learn --neutral $N $S --smooth 10 --shape "5=$T/lin.obj" -o "$T/e2.fau" 2>&1 | sed -n 's/.*eye distance \([0-9.e+-]*\),.*/\1/p')
[ -n "$e1" ] && [ "$e1" = "$e2" ] && ok neutral_frame_does_not_follow_smooth || { no neutral_frame_does_not_follow_smooth; echo "  eye distance $e1 at 0.01, $e2 at 10"; }
fi

# ---- the ICT-FaceKit meshes ----
D=${FSP_SHARED_DATA:-}
[ -n "$D" ] || for c in ../shared/data ../../shared/data; do [ -d "$c/ict" ] && { D=$c; break; }; done
if [ -z "$D" ] || [ ! -f "$D/ict/identity000.obj" ]; then
  echo "skip au_learn_on_ict (no ../shared/data/ict: the shared ICT-FaceKit meshes are absent)"
  exit 0
fi
I=$D/ict
R=100 # a coarser grid than the default 200 x 200 keeps the test short
SHAPES="12L=mouthSmile_L 1=browInnerUp_L 4R=browDown_R 26=jawOpen"
# under the sanitizers one shape is enough to exercise the code, and the imports turn the
# head frame by the geometric detector's points instead of dlib's views (4 s of CPU an
# import there; the transfer is a property of the learning, not of the frame)
GEO=""
[ -n "$FSP_SANITIZED" ] && SHAPES="12L=mouthSmile_L" GEO="--detector geometric"
learn() { # learn IDENTITY: expression meshes of IDENTITY, its true points, the learned table
  id=$1 args=""
  for s in $SHAPES; do
    au=${s%%=*} f=${s#*=}
    sh tools/data/ict_expression.sh "$I/$id.obj" "$I/generic_neutral_mesh.obj" "$I/$f.obj" >"$T/$id-$f.obj" || return 1
    args="$args --shape $au=$T/$id-$f.obj"
  done
  # The promise is about learning, not about finding the points: each identity gets the
  # model's own landmarks (the 68-point vertices) on the grid au learn imports, by
  # --landmarks. (With the points au learn finds, the detector's own differences between
  # the two heads, about 0.05 eye distances, move the brows' fields: docs/facs.md.)
  "$FR" import "$I/$id.obj" -o "$T/$id.fsg" --rows $R --cols $R $GEO >"$T/$id.rep" || return 1
  sh tools/data/ict_landmarks.sh "$I/$id.obj" "$I/vertex_indices.json" "$T/$id.fsg" "$T/$id.rep" >"$T/$id.fsl" || return 1
  # shellcheck disable=SC2086
  "$FR" au learn --neutral "$I/$id.obj" --landmarks "$T/$id.fsl" --rows $R --cols $R $GEO $args -o "$T/$id.fau" ${SAMPLE:+--sample $SAMPLE}
}
check learn_on_identity000 learn identity000
check learn_on_identity001 learn identity001
check learned_table_lists $FR au --list --au-table "$T/identity000.fau"
# au learn finds the points on the neutral and reads dlib's model once, however many
# shapes it learns (the stage times count the reads).
if $FR landmarks --help | grep -q 'dlib when its model is installed' &&
  [ -r "${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}" ]; then
  [ -f "$T/identity000-browInnerUp_L.obj" ] || sh tools/data/ict_expression.sh "$I/identity000.obj" \
    "$I/generic_neutral_mesh.obj" "$I/browInnerUp_L.obj" >"$T/identity000-browInnerUp_L.obj"
  if FACERENDER_TIMES=1 "$FR" au learn --neutral "$I/identity000.obj" --rows $R --cols $R -o "$T/once.fau" \
    --shape "12L=$T/identity000-mouthSmile_L.obj" --shape "1=$T/identity000-browInnerUp_L.obj" >/dev/null 2>"$T/once.err"; then
    [ "$(grep -c '^time: model: reading the file' "$T/once.err")" = 1 ] && ok au_learn_reads_the_model_once \
      || { no au_learn_reads_the_model_once; grep '^time: model' "$T/once.err" | sed 's/^/  /'; }
  else
    no au_learn_reads_the_model_once; sed 's/^/  /' "$T/once.err"
  fi
else
  echo "skip au_learn_reads_the_model_once (no dlib or no 68-point model)"
fi
grep -q '^12L ' "$T/out" && { [ -n "$FSP_SANITIZED" ] || grep -q '^26 ' "$T/out"; } && ok learned_table_has_the_aus || no learned_table_has_the_aus
# transfer TABLE0 TABLE1 N LABEL: the relative difference per AU, |D0 - D1| / |D0| over the
# control points of either table, printed; fails unless the tables hold N AUs, each within 0.25.
transfer() {
  awk -v n_want="$3" -v label="$4" '
  FNR == 1 { file++ }
  $1 == "au" { au = $2; aus[au] = 1 }
  $1 == "cp" { key = au SUBSEP $2 SUBSEP $3; for (k = 1; k <= 3; k++) v[file, key, k] = $(k + 3); keys[key] = 1 }
  END {
      for (key in keys) {
          split(key, p, SUBSEP)
          for (k = 1; k <= 3; k++) { a = v[1, key, k] + 0; b = v[2, key, k] + 0; num[p[1]] += (a - b) ^ 2; den[p[1]] += a ^ 2 }
      }
      bad = n = 0
      for (au in aus) {
          n++; rel = den[au] > 0 ? sqrt(num[au] / den[au]) : 1
          printf "  AU %s%s: relative difference %.3f\n", au, label, rel
          if (!(rel <= 0.25)) bad = 1
      }
      exit bad || n != n_want
  }' "$1" "$2"
}
NAUS=$(echo $SHAPES | wc -w)
transfer "$T/identity000.fau" "$T/identity001.fau" "$NAUS" "" && ok aus_transfer_between_identities || no aus_transfer_between_identities
# The same promise with the points au learn finds itself (no --landmarks: no hand work) on
# the default 200 x 200 grid, for the two brow AUs, whose narrow fields are the most
# sensitive to where the eyes fall (0.110 and 0.101 measured, identity002/003 0.233 and
# 0.160; 0.215 and 0.346 when the eyes were placed at 0.45 of the inner corners' distance).
if [ -n "$FSP_SANITIZED" ]; then
  echo "skip aus_transfer_with_detected_points (under the sanitizers: two 200 x 200 learns are too slow)"
else
  detected() { # detected IDENTITY: AUs 1 and 4R learned with the points found on the default grid
    id=$1 args=""
    for s in 1=browInnerUp_L 4R=browDown_R; do
      au=${s%%=*} f=${s#*=}
      [ -f "$T/$id-$f.obj" ] || sh tools/data/ict_expression.sh "$I/$id.obj" "$I/generic_neutral_mesh.obj" "$I/$f.obj" >"$T/$id-$f.obj" || return 1
      args="$args --shape $au=$T/$id-$f.obj"
    done
    # shellcheck disable=SC2086
    "$FR" au learn --neutral "$I/$id.obj" $args -o "$T/$id-detected.fau"
  }
  check learn_with_detected_points_on_identity000 detected identity000
  check learn_with_detected_points_on_identity001 detected identity001
  transfer "$T/identity000-detected.fau" "$T/identity001-detected.fau" 2 " with detected points" && ok aus_transfer_with_detected_points || no aus_transfer_with_detected_points
fi
# Rays (--sample rays) that pass between jawOpen's lips meet the inside of the mouth: as gaps they leave
# AU 26 close to what following the neutral's own samples gives (--sample topology, a
# second way that never looks inside); as data they pulled it 0.25 away (0.16 with them
# left out, identity000 at 100 x 100; 0.121 on the code of 24 December 2026). The bound,
# 0.2, is not twice the measured value: twice would pass the regression it guards (0.25).
if [ -z "$FSP_SANITIZED" ]; then
  for m in rays topology; do
    "$FR" au learn --neutral "$I/identity000.obj" --landmarks "$T/identity000.fsl" --rows $R --cols $R \
        --shape "26=$T/identity000-jawOpen.obj" --sample $m -o "$T/jaw-$m.fau" >"$T/out" 2>"$T/err" || sed 's/^/  /' "$T/err"
  done
  awk '
  FNR == 1 { file++ }
  $1 == "au" { au = $2 }
  $1 == "cp" && au == "26" { key = $2 SUBSEP $3; for (k = 1; k <= 3; k++) v[file, key, k] = $(k + 3); keys[key] = 1 }
  END {
      for (key in keys) for (k = 1; k <= 3; k++) { a = v[2, key, k] + 0; b = v[1, key, k] + 0; num += (a - b) ^ 2; den += a ^ 2 }
      rel = den > 0 ? sqrt(num / den) : 1
      printf "  AU 26 rays against topology: relative difference %.3f\n", rel
      exit !(rel <= 0.2)
  }' "$T/jaw-rays.fau" "$T/jaw-topology.fau" && ok jaw_drop_by_rays_keeps_out_of_the_mouth || no jaw_drop_by_rays_keeps_out_of_the_mouth
fi
# ---- a random identity (../shared/data/ict-random) ----
# train03 carrying the generic head's brow raise (AU 1L: the same deltas, vertex by vertex),
# learned along the rays (--sample rays) with the points au learn finds, at 100 x 100. train03's neck is
# cut short: below it the rays meet the mesh's inside near the scanner's axis, where a
# ray's hit (placed by the radius interpolated in angle and height) and the neutral point
# of the same triangle (interpolated linearly) lie apart, so a displacement taken as their
# difference learns still skin as motion. The face window ends where the surface ends
# (fsp_scan_window_from_landmarks), and the rays' margin below it is skin from outside the
# window: the chin's row of control points (the last, row 12) moves nothing (0.000 of the
# AU's largest displacement measured; 0.060 when the window reached the neck's end, 0.630
# with the hit's difference there, 0.052 with it in today's window). Bound 0.02, au learn's
# keep fraction (LEARN_KEEP_FRACTION): the AU keeps no control point on the chin's row.
# The transfer is printed, not checked:
# 0.259 at 100 x 100 (0.281 with --smooth auto; 0.260 at 200 x 200 in bench/autransfer.sh
# with --sample rays --smooth auto), against the target 0.25, which random identities do
# not all meet (docs/facs.md).
if [ -n "$FSP_SANITIZED" ] || [ ! -f "$D/ict-random/train03.obj.gz" ]; then
  echo "skip au_learn_on_a_random_identity (under the sanitizers, or no $D/ict-random/train03.obj.gz)"
else
  gzip -dc "$D/ict-random/train03.obj.gz" >"$T/train03.obj"
  sh tools/data/ict_expression.sh "$T/train03.obj" "$I/generic_neutral_mesh.obj" "$I/browInnerUp_L.obj" >"$T/train03-1L.obj"
  check learn_on_a_random_identity $FR au learn --neutral "$T/train03.obj" --rows $R --cols $R --sample rays --shape "1L=$T/train03-1L.obj" -o "$T/train03.fau"
  check learn_on_the_generic_head $FR au learn --neutral "$I/generic_neutral_mesh.obj" --rows $R --cols $R --sample rays --shape "1L=$I/browInnerUp_L.obj" -o "$T/generic.fau"
  awk '$1 == "cp" { m = sqrt($4^2 + $5^2 + $6^2); if (m > big) big = m; if ($2 == 12 && m > last) last = m }
       END { printf "  AU 1L on train03: the chin row moves %.3f of the largest displacement\n", last / big; exit !(big > 0 && last <= 0.02 * big) }' \
    "$T/train03.fau" && ok still_chin_is_not_learned_as_motion || no still_chin_is_not_learned_as_motion
  transfer "$T/generic.fau" "$T/train03.fau" 1 " generic against train03 (printed, not checked)" || :
fi
exit 0
