#!/bin/sh
# bench/autransfer.sh — do learned action units transfer between identities? The ICT-FaceKit
# generic neutral's expression shapes (DATA/ict) are learned by `facerender au learn` on the
# generic head, and the same expression deltas, added vertex by vertex to a random identity
# of DATA/ict-random (the model is linear and all share its topology), are learned on that
# identity; both with the points au learn finds itself (no --landmarks) at its defaults.
# Per AU: the relative difference of the control-point displacement fields (face-frame
# units), |D_random - D_generic| / |D_generic| over every control point of either table, as
# tests/cli_au_learn.sh measures it between identity000 and identity001. Target <= 0.25.
# Beside it the same on the surface: the displacement fields the control points give the mask,
# sampled on the 61 x 79 (u, w) lattice of its parameter domain (the tessellator's default
# grid). And what smoothing costs: au learn's residual per AU (its surface displacement against
# the shape's own skin motion at the neutral's samples, rms relative to that motion) on the
# generic head and, as a mean, on the random heads. --smooth L is passed to au learn.
#
# With --points model, each neutral gets the model's own landmarks instead (the 68-point
# vertices' eye centres and mouth corners on the grid au learn imports, by --landmarks, as
# tests/cli_au_learn.sh does): what remains is the window's and the face frame's doing.
#
# au learn registers every neutral's parameters to the template (its default: the built-in
# one, data/share/ict.fst, the generic head's own; --template FILE another); --param pinned
# learns on the pinned parameters instead.
#
# usage: sh bench/autransfer.sh [--heads N] [--first K] [--points detected|model] [--smooth L]
#                               [--param pinned|registered] [--template FILE]
#                               [--data DIR] [--facerender FR]
#   the random heads trainK .. train(K+N-1) (default K 0, N 5); DIR holds ict/ and ict-random/
#   (default $FSP_SHARED_DATA, else ../shared/data); FR defaults to build/facerender.
# Run from the top of the source tree after `make`.
set -e
N=5 K=0 P=detected S= PARAM=registered TPL= D=${FSP_SHARED_DATA:-../shared/data} FR=${FACERENDER:-build/facerender}
while [ $# -gt 0 ]; do
  case $1 in
  --heads) N=$2; shift 2 ;;
  --first) K=$2; shift 2 ;;
  --points) P=$2; shift 2 ;;
  --smooth) S=$2; shift 2 ;;
  --param) PARAM=$2; shift 2 ;;
  --template) TPL=$2; shift 2 ;;
  --data) D=$2; shift 2 ;;
  --facerender) FR=$2; shift 2 ;;
  *) echo "usage: $0 [--heads N] [--first K] [--points detected|model] [--smooth L] [--param pinned|registered] [--template FILE] [--data DIR] [--facerender FR]" >&2; exit 2 ;;
  esac
done
case $P in detected|model) ;; *) echo "$0: --points takes detected or model" >&2; exit 2 ;; esac
case $PARAM in pinned|registered) reg="--param $PARAM${TPL:+ --template $TPL}" ;; *) echo "$0: --param takes pinned or registered" >&2; exit 2 ;; esac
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
  "$FR" au learn --neutral "$neutral" $lm ${S:+--smooth $S} $reg $args -o "$T/$name.fau" --quiet >"$T/$name.log" 2>&1 ||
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
# surfdiff A.fau B.fau NAME: the same on the surface, one line per AU of A: the displacement
# fields sum_rc N_r(u) M_c(w) d_rc (face-frame units) on the 61 x 79 lattice of the mask's whole
# parameter domain (u in [0, 10], w in [0, 13], the tessellator's default grid; the trim holes
# included), |S_B - S_A| / |S_A| over the lattice
surfdiff() {
  awk -v name="$3" '
  function basis(t, kn, nk, n, N,    i, k, a, b, lo, hi) { # N[0..n-1]: cubic B-splines at t
      for (i = 0; i < nk - 1; i++) N[i] = (kn[i] <= t && t < kn[i + 1]) ? 1 : 0
      if (t >= kn[nk - 1]) for (i = nk - 2; i >= 0; i--) if (kn[i] < kn[i + 1]) { N[i] = 1; break }
      for (k = 1; k <= 3; k++)
          for (i = 0; i < nk - 1 - k; i++) {
              lo = kn[i + k] - kn[i]; hi = kn[i + k + 1] - kn[i + 1]
              a = lo > 0 ? (t - kn[i]) / lo * N[i] : 0; b = hi > 0 ? (kn[i + k + 1] - t) / hi * N[i + 1] : 0
              N[i] = a + b
          }
  }
  BEGIN {
      NU = 13; NW = 16; LU = 61; LW = 79
      for (i = 0; i < 17; i++) ku[i] = i < 4 ? 0 : i > 12 ? 10 : i - 3
      for (i = 0; i < 20; i++) kw[i] = i < 4 ? 0 : i > 15 ? 13 : i - 3
      for (a = 0; a < LU; a++) { basis(10 * a / (LU - 1), ku, 17, NU, N); for (r = 0; r < NU; r++) Bu[a, r] = N[r] }
      for (b = 0; b < LW; b++) { basis(13 * b / (LW - 1), kw, 20, NW, N); for (c = 0; c < NW; c++) Bw[b, c] = N[c] }
  }
  FNR == 1 { file++ }
  $1 == "au" { au = $2; if (file == 1) order[++n] = au; has[file, au] = 1 }
  $1 == "cp" { for (k = 1; k <= 3; k++) d[file, au, $2, $3, k] = $(k + 3) }
  END {
      for (i = 1; i <= n; i++) {
          au = order[i]; num = 0; den = 0
          for (a = 0; a < LU; a++) {
              for (c = 0; c < NW; c++) for (k = 1; k <= 3; k++) {
                  sa = 0; sb = 0
                  for (r = 0; r < NU; r++) if (Bu[a, r] != 0) { sa += Bu[a, r] * d[1, au, r, c, k]; sb += Bu[a, r] * d[2, au, r, c, k] }
                  ta[c, k] = sa; tb[c, k] = sb
              }
              for (b = 0; b < LW; b++) for (k = 1; k <= 3; k++) {
                  sa = 0; sb = 0
                  for (c = 0; c < NW; c++) if (Bw[b, c] != 0) { sa += Bw[b, c] * ta[c, k]; sb += Bw[b, c] * tb[c, k] }
                  num += (sb - sa) ^ 2; den += sa ^ 2
              }
          }
          printf "%s %s %.4f\n", name, au, (den > 0 && has[2, au] ? sqrt(num / den) : 1)
      }
  }' "$1" "$2"
}
# residual LOG NAME: au learn's residual per AU (its surface displacement against the shape's
# own skin motion at the neutral's samples, relative; 0 is that motion exactly)
residual() {
  awk -v name="$2" '$1 == "AU" { for (k = 1; k < NF; k++) if ($k == "residual") { v = $(k + 1); sub(/,$/, "", v); print name, $2, v } }' "$1"
}
t0=$(date +%s)
learn generic "$I/generic_neutral_mesh.obj" || { echo "autransfer: au learn failed on the generic head"; exit 1; }
: >"$T/rel"; : >"$T/surf"; : >"$T/resr"
i=$K
while [ "$i" -lt $((K + N)) ]; do
  name=$(printf train%02d "$i")
  src=$D/ict-random/$name.obj.gz
  if [ ! -f "$src" ]; then echo "$name: skipped, $src is absent"; i=$((i + 1)); continue; fi
  gzip -dc "$src" >"$T/$name.obj"
  if learn "$name" "$T/$name.obj"; then
    reldiff "$T/generic.fau" "$T/$name.fau" "$name" >>"$T/rel"
    surfdiff "$T/generic.fau" "$T/$name.fau" "$name" >>"$T/surf"
    residual "$T/$name.log" "$name" >>"$T/resr"
  else
    echo "$name: au learn failed (the message above)"
    echo "$name failed 1" >>"$T/rel"
    echo "$name failed 1" >>"$T/surf"
  fi
  rm -f "$T/$name.obj"
  i=$((i + 1))
done
# table FILE LABEL: the per-head table of FILE's lines "head au value", its mean, worst and
# count beyond 0.25 per AU, and one summary line
table() {
  awk -v label="$2" '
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
    if (m) { for (i = 1; i <= n; i++) { all += s[i] / m; if (mx[i] > top) top = mx[i]; nover += over[i] }
             printf "%s: mean %.3f, worst %.3f, %d of %d beyond 0.25\n", label, all / n, top, nover, n * m }
}' "$1"
}
echo "# AU transfer: generic head's expression deltas on random identities, au learn with $P points${S:+, --smooth $S}"
echo "# command: sh bench/autransfer.sh --heads $N --first $K --points $P${S:+ --smooth $S}${reg:+ $reg} --data $D ($(($(date +%s) - t0)) s)"
echo "# control points: relative difference |D_random - D_generic| / |D_generic| per AU (target <= 0.25)"
table "$T/rel" "control points"
echo "# surface: the same of the displacement fields on the 61 x 79 (u, w) lattice of the mask"
table "$T/surf" "surface"
echo "# fidelity: au learn's residual per AU (the AU's surface displacement against the shape's own"
echo "# skin motion at the neutral's samples, rms relative to that motion; 0: the motion exactly)"
residual "$T/generic.log" generic >"$T/res"
table "$T/res" "residual, generic head" | grep -v '^| \(mean\|worst\|beyond\) ' | sed 's/, [0-9]* of [0-9]* beyond 0.25$//'
table "$T/resr" "residual, random heads" | grep -v '^| \(train\|beyond\)' | sed 's/, [0-9]* of [0-9]* beyond 0.25$//'
