#!/bin/sh
# tests/cli_au_learn.sh — facerender au learn: bad input names the file or option; on the
# shared ICT-FaceKit meshes (skipped, saying so, when ../shared/data is absent) the table
# reads back, and an AU learned on one identity equals the AU learned on another identity
# carrying the same expression deltas (relative difference of the control-point
# displacement fields, face-frame units, <= 0.25; the issue's target).
FR=${FACERENDER:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
ok() { echo "ok $*"; }
no() { echo "not ok $*"; }
check() {
  name=$1; shift
  if "$@" >"$T/out" 2>"$T/err"; then ok "$name"; else no "$name"; sed 's/^/  /' "$T/err"; fi
}
expect_exit() { # expect_exit NAME CODE PATTERN COMMAND...
  name=$1 code=$2 pat=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err"; then ok "$name"
  else no "$name (exit $rc, want $code; stderr:)"; sed 's/^/  /' "$T/err"; fi
}

# ---- bad input (small meshes made here) ----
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
printf 'facespline-landmarks 1\nright_eye 60 80\nleft_eye 60 120\nright_mouth 120 85\nleft_mouth 120 115\n' >"$T/q.fsl"
L="--neutral $T/quad.obj --landmarks $T/q.fsl -o $T/x.fau"
expect_exit unknown_au_name_is_usage 2 "'smile' is not an AU identifier" $FR au learn $L --shape "smile=$T/quad.obj"
expect_exit au_number_out_of_range_is_usage 2 "'100' is not an AU identifier" $FR au learn $L --shape "100=$T/quad.obj"
expect_exit shape_without_mesh_is_usage 2 "expected AU=MESH" $FR au learn $L --shape "12L="
expect_exit same_au_twice_is_usage 2 "AU 12L is already given" $FR au learn $L --shape "12L=$T/quad.obj" --shape "12L=$T/quad.obj"
expect_exit au_and_its_half_is_usage 2 "AU 12L is already given" $FR au learn $L --shape "12=$T/quad.obj" --shape "12L=$T/quad.obj"
expect_exit missing_output_is_usage 2 "needs --neutral" $FR au learn --neutral "$T/quad.obj" --landmarks "$T/q.fsl" --shape "1=$T/quad.obj"
expect_exit missing_landmarks_is_usage 2 "needs --landmarks" $FR au learn --neutral "$T/quad.obj" -o "$T/x.fau" --shape "1=$T/quad.obj"
expect_exit bad_smooth_is_usage 2 "\\--smooth: 'x'" $FR au learn $L --shape "1=$T/quad.obj" --smooth x
expect_exit missing_neutral_names_the_file 1 "nonexistent.obj" $FR au learn --neutral "$T/nonexistent.obj" --landmarks "$T/q.fsl" -o "$T/x.fau" --shape "1=$T/quad.obj"
expect_exit missing_shape_names_the_file 1 "gone.obj" $FR au learn $L --shape "1=$T/gone.obj"
expect_exit mismatched_vertex_counts_name_the_shape 1 "tri.obj: 3 vertices, the neutral .*quad.obj has 4" $FR au learn $L --shape "1=$T/tri.obj"
printf 'facespline-landmarks 1\nright_eye 60 80\n' >"$T/short.fsl"
expect_exit incomplete_landmarks_name_the_file 1 "short.fsl" $FR au learn --neutral "$T/quad.obj" --landmarks "$T/short.fsl" -o "$T/x.fau" --shape "1=$T/quad.obj"
[ ! -e "$T/x.fau" ] && ok failed_learn_leaves_no_output || no failed_learn_leaves_no_output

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
# under the sanitizers one shape is enough to exercise the code
[ -n "$FSP_SANITIZED" ] && SHAPES="12L=mouthSmile_L"
learn() { # learn IDENTITY: expression meshes of IDENTITY, its landmarks, the learned table
  id=$1 args=""
  for s in $SHAPES; do
    au=${s%%=*} f=${s#*=}
    sh tools/data/ict_expression.sh "$I/$id.obj" "$I/generic_neutral_mesh.obj" "$I/$f.obj" >"$T/$id-$f.obj" || return 1
    args="$args --shape $au=$T/$id-$f.obj"
  done
  "$FR" import "$I/$id.obj" -o "$T/$id.fsg" --rows $R --cols $R --axis 0 0 >/dev/null || return 1
  sh tools/data/ict_landmarks.sh "$I/$id.obj" "$I/vertex_indices.json" "$T/$id.fsg" >"$T/$id.fsl" || return 1
  # shellcheck disable=SC2086
  "$FR" au learn --neutral "$I/$id.obj" --landmarks "$T/$id.fsl" --rows $R --cols $R $args -o "$T/$id.fau"
}
check learn_on_identity000 learn identity000
check learn_on_identity001 learn identity001
check learned_table_lists $FR au --list --au-table "$T/identity000.fau"
grep -q '^12L ' "$T/out" && { [ -n "$FSP_SANITIZED" ] || grep -q '^26 ' "$T/out"; } && ok learned_table_has_the_aus || no learned_table_has_the_aus
# Relative difference per AU: |D0 - D1| / |D0| over the control points of either table.
awk '
FNR == 1 { file++ }
$1 == "au" { au = $2; aus[au] = 1 }
$1 == "cp" { key = au SUBSEP $2 SUBSEP $3; for (k = 1; k <= 3; k++) v[file, key, k] = $(k + 3); keys[key] = 1 }
END {
    for (key in keys) {
        split(key, p, SUBSEP)
        for (k = 1; k <= 3; k++) {
            a = v[1, key, k] + 0; b = v[2, key, k] + 0
            num[p[1]] += (a - b) ^ 2; den[p[1]] += a ^ 2
        }
    }
    bad = 0
    for (au in aus) {
        rel = sqrt(num[au] / den[au])
        printf "AU %s: relative difference %.3f\n", au, rel
        if (!(rel <= 0.25)) bad = 1
    }
    exit bad
}' "$T/identity000.fau" "$T/identity001.fau" >"$T/rel" 2>&1
st=$?
sed 's/^/  /' "$T/rel"
[ $st -eq 0 ] && ok aus_transfer_between_identities || no aus_transfer_between_identities
exit 0
