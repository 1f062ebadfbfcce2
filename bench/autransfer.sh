#!/bin/sh
# bench/autransfer.sh — do learned action units transfer between identities? The ICT-FaceKit
# generic neutral's expression shapes (DATA/ict) are learned by `facerender au learn` on the
# generic head, and the same expression deltas, added vertex by vertex to a random identity
# of DATA/ict-random (the model is linear and all share its topology), are learned on that
# identity; both with the points au learn finds itself (no --landmarks) at its defaults.
# Per AU: the relative difference of the control-point displacement fields (face-frame
# units), |D_random - D_generic| / |D_generic| over every control point of either table, as
# tests/cli_au_learn.sh measures it between identity000 and identity001. Target <= 0.25.
#
# With --points model, each neutral gets the model's own landmarks instead (the 68-point
# vertices' eye centres and mouth corners on the grid au learn imports, by --landmarks, as
# tests/cli_au_learn.sh does): what remains is the window's and the face frame's doing.
#
# usage: sh bench/autransfer.sh [--heads N] [--first K] [--points detected|model] [--data DIR]
#                               [--facerender FR]
#   the random heads trainK .. train(K+N-1) (default K 0, N 5); DIR holds ict/ and ict-random/
#   (default $FSP_SHARED_DATA, else ../shared/data); FR defaults to build/facerender.
# Run from the top of the source tree after `make`.
set -e
N=5 K=0 P=detected D=${FSP_SHARED_DATA:-../shared/data} FR=${FACERENDER:-build/facerender}
while [ $# -gt 0 ]; do
  case $1 in
  --heads) N=$2; shift 2 ;;
  --first) K=$2; shift 2 ;;
  --points) P=$2; shift 2 ;;
  --data) D=$2; shift 2 ;;
  --facerender) FR=$2; shift 2 ;;
  *) echo "usage: $0 [--heads N] [--first K] [--points detected|model] [--data DIR] [--facerender FR]" >&2; exit 2 ;;
  esac
done
case $P in detected|model) ;; *) echo "$0: --points takes detected or model" >&2; exit 2 ;; esac
case $N$K in *[!0-9]*) echo "$0: --heads and --first take whole numbers" >&2; exit 2 ;; esac
I=$D/ict
for f in "$I/generic_neutral_mesh.obj" "$D/ict-random/train00.obj.gz"; do
  [ -f "$f" ] || { echo "autransfer: skipped, $f is absent"; exit 0; }
done
T=$(mktemp -d); [ -n "$AUTRANSFER_KEEP" ] || trap 'rm -rf "$T"' EXIT; [ -z "$AUTRANSFER_KEEP" ] || echo "kept: $T"
SHAPES="1L=browInnerUp_L 1R=browInnerUp_R 2L=browOuterUp_L 2R=browOuterUp_R 4L=browDown_L 4R=browDown_R
6L=cheekSquint_L 6R=cheekSquint_R 12L=mouthSmile_L 12R=mouthSmile_R 15L=mouthFrown_L 15R=mouthFrown_R
26=jawOpen 45L=eyeBlink_L 45R=eyeBlink_R"
learn() { # learn NAME NEUTRAL.obj: every shape's deltas on NEUTRAL, learned into $T/NAME.fau
  name=$1 neutral=$2 args=""
  for s in $SHAPES; do
    au=${s%%=*} f=${s#*=}
    if [ "$name" = generic ]; then
      args="$args --shape $au=$I/$f.obj"
    else
      sh tools/data/ict_expression.sh "$neutral" "$I/generic_neutral_mesh.obj" "$I/$f.obj" >"$T/$name-$f.obj"
      args="$args --shape $au=$T/$name-$f.obj"
    fi
  done
  lm=""
  if [ "$P" = model ]; then
    "$FR" import "$neutral" -o "$T/$name.fsg" --quiet >"$T/$name.rep" 2>&1 &&
      sh tools/data/ict_landmarks.sh "$neutral" "$I/vertex_indices.json" "$T/$name.fsg" "$T/$name.rep" >"$T/$name.fsl" ||
      { sed 's/^/  /' "$T/$name.rep"; return 1; }
    lm="--landmarks $T/$name.fsl"
  fi
  # shellcheck disable=SC2086
  "$FR" au learn --neutral "$neutral" $lm $args -o "$T/$name.fau" --quiet >"$T/$name.log" 2>&1 ||
    { sed 's/^/  /' "$T/$name.log"; return 1; }
  rm -f "$T/$name"-*.obj
}
# reldiff A.fau B.fau NAME: one line per AU of A, |B - A| / |A| over the control points of either
reldiff() {
  awk -v name="$3" '
  FNR == 1 { file++ }
  $1 == "au" { au = $2; if (file == 1) { aus[au] = 1; order[++n] = au } }
  $1 == "cp" { key = au SUBSEP $2 SUBSEP $3; for (k = 1; k <= 3; k++) v[file, key, k] = $(k + 3); keys[key] = 1 }
  END {
      for (key in keys) {
          split(key, p, SUBSEP)
          for (k = 1; k <= 3; k++) { a = v[1, key, k] + 0; b = v[2, key, k] + 0; num[p[1]] += (a - b) ^ 2; den[p[1]] += a ^ 2 }
      }
      for (i = 1; i <= n; i++) { au = order[i]; printf "%s %s %.4f\n", name, au, (den[au] > 0 ? sqrt(num[au] / den[au]) : 1) }
  }' "$1" "$2"
}
t0=$(date +%s)
learn generic "$I/generic_neutral_mesh.obj" || { echo "autransfer: au learn failed on the generic head"; exit 1; }
: >"$T/rel"
i=$K
while [ "$i" -lt $((K + N)) ]; do
  name=$(printf train%02d "$i")
  src=$D/ict-random/$name.obj.gz
  if [ ! -f "$src" ]; then echo "$name: skipped, $src is absent"; i=$((i + 1)); continue; fi
  gzip -dc "$src" >"$T/$name.obj"
  if learn "$name" "$T/$name.obj"; then
    reldiff "$T/generic.fau" "$T/$name.fau" "$name" >>"$T/rel"
  else
    echo "$name: au learn failed (the message above)"
    echo "$name failed 1" >>"$T/rel"
  fi
  rm -f "$T/$name.obj"
  i=$((i + 1))
done
echo "# AU transfer: generic head's expression deltas on random identities, au learn with $P points"
echo "# relative difference |D_random - D_generic| / |D_generic| per AU (target <= 0.25)"
echo "# command: sh bench/autransfer.sh --heads $N --first $K --points $P --data $D ($(($(date +%s) - t0)) s)"
awk '
$2 == "failed" { failed[$1] = 1; next }
{ heads[$1] = 1; if (!($2 in seen)) { seen[$2] = 1; order[++n] = $2 } r[$1, $2] = $3 }
END {
    printf "| head |"; for (i = 1; i <= n; i++) printf " %s |", order[i]; printf " worst |\n|---|"
    for (i = 1; i <= n; i++) printf "---:|"; printf "---:|\n"
    for (h in heads) hs[++m] = h
    for (a = 1; a <= m; a++) for (b = a + 1; b <= m; b++) if (hs[b] < hs[a]) { t = hs[a]; hs[a] = hs[b]; hs[b] = t }
    for (a = 1; a <= m; a++) {
        h = hs[a]; w = 0; printf "| %s |", h
        for (i = 1; i <= n; i++) { x = r[h, order[i]]; printf " %.3f |", x; if (x > w) w = x
            s[i] += x; if (x > mx[i]) mx[i] = x; if (x > 0.25) over[i]++ }
        printf " %.3f |\n", w
    }
    if (m) {
        printf "| mean |"; for (i = 1; i <= n; i++) printf " %.3f |", s[i] / m; printf " |\n"
        printf "| worst |"; for (i = 1; i <= n; i++) printf " %.3f |", mx[i]; printf " |\n"
        printf "| beyond 0.25 |"; for (i = 1; i <= n; i++) printf " %d of %d |", over[i] + 0, m; printf " |\n"
    }
    for (h in failed) printf "%s: au learn failed\n", h
}' "$T/rel"
