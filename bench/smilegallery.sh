#!/bin/sh
# bench/smilegallery.sh [--out DIR] [--data DIR] [--facerender FR] [--only WORD]
#                       [--no-made] [--heads DIR] [--docs FILE]
# A user's two commands on every kind of head, and a contact sheet to look at:
#
#     facerender fit HEAD -o head.fsm
#     facerender render head.fsm --expr friendly -o head.png
#
# run exactly so (plus --json and --quiet on the fit for its figures, a neutral render for
# contrast) on: the random ICT identities (DATA/ict-random), the shared ICT heads (DATA/ict),
# Fran (DATA/fran and the shipped data/fran; once more with her colour by --texture), the
# shipped sculpted bust (tests/data), the made heads of bench/make_testheads.sh (busts,
# sculpted heads with eye holes, turned and pitched, closed eyes, smiling, mouths open
# wide and in an open smile, with teeth and tongue or as a hole) and a few more
# made here by tools/data/make_testhead.py: the plain head turned -35 and pitched -15
# degrees, with its eyes closed, smiling, and scaled by 1e-3, by 100 and into inches. A
# head whose data are absent is skipped, saying so. Paths without spaces.
#
# Per head, in DIR (default /tmp/smilegallery): NAME.fsm, NAME.json (fit --json),
# NAME.fit.err, NAME-neutral.png, NAME-friendly.png, NAME-overlay.png (the neutral mask
# drawn half transparent over the imported scan, in the same camera: the eye and mouth
# holes over the scan's eyes and mouth say the mask sits right), NAME-34.png (friendly,
# seen three-quarter) and NAME-strip.png (the four side by side, labelled). DIR/gallery.tsv: one line a head (exit codes, detector,
# its score and lowest confidence; rms_closest, max_closest and the mask's feature points
# against the found ones, in eye distances; the grid's valid samples of 40000; the fit's
# wall seconds); DIR/sheet.png every strip. The pictures are what to look at: no figure
# here sees a tangled mouth or a mask hanging over no data, and landmarkbench --head
# measures the made heads against their truth. --docs FILE writes a
# compact sheet of the friendly faces alone (a few hundred KB) for the README. --only WORD
# keeps the heads whose name holds WORD. --heads DIR takes the made heads from DIR (default
# DIR/heads of --out), making there only those it lacks: another run's made heads re-used.
# Needs ImageMagick's montage and composite (a bench-time tool; nothing make check runs
# uses it) and python3 (the JSON figures, make_testhead.py). Run from the top of the tree.
set -u
OUT=/tmp/smilegallery D=../shared/data FR=build/facerender ONLY='' MADE=1 DOCS='' H=''
while [ $# -gt 0 ]; do
  case $1 in
    --out) OUT=$2; shift 2 ;;
    --data) D=$2; shift 2 ;;
    --facerender) FR=$2; shift 2 ;;
    --only) ONLY=$2; shift 2 ;;
    --no-made) MADE=0; shift ;;
    --heads) H=$2; shift 2 ;;
    --docs) DOCS=$2; shift 2 ;;
    *) echo "usage: bench/smilegallery.sh [--out DIR] [--data DIR] [--facerender FR] [--only WORD] [--no-made] [--heads DIR] [--docs FILE]" >&2
       exit 2 ;;
  esac
done
[ -x "$FR" ] || { echo "smilegallery: $FR is not built (make)" >&2; exit 1; }
for t in montage composite python3; do
  command -v $t >/dev/null 2>&1 || { echo "smilegallery: $t is not installed" >&2; exit 1; }
done
H=${H:-$OUT/heads}
mkdir -p "$OUT" "$H" || exit 1
LIST=$OUT/heads.list
: >"$LIST"

# add NAME MESH [FIT OPTIONS...]: one head of the gallery, when its mesh is there.
add() {
  n=$1 m=$2; shift 2
  if [ ! -f "$m" ]; then echo "smilegallery: $n: $m is absent, skipped" >&2; return; fi
  case $n in *"$ONLY"*) printf '%s\t%s\t%s\n' "$n" "$m" "$*" >>"$LIST" ;; esac
}

for f in "$D"/ict-random/train*.obj.gz; do
  [ -f "$f" ] || { echo "smilegallery: $D/ict-random is absent, skipped" >&2; break; }
  b=${f##*/}; add "${b%.obj.gz}" "$f"
done
add generic "$D/ict/generic_neutral_mesh.obj"
for i in 0 1 2 3 4; do add "identity00$i" "$D/ict/identity00$i.obj"; done
add fran "$D/fran/fran_cut.vtk"
add fran-colour "$D/fran/fran_cut.vtk" --texture "$D/fran/fran_cut.png"
add fran-shipped data/fran/fran_cut.vtk
add ict-shipped data/ict/generic_neutral_mesh.obj.gz
add sculpted_bust-shipped tests/data/sculpted_bust.obj.gz

I=$D/ict
if [ "$MADE" = 1 ] && [ -f "$I/vertex_indices.json" ] && [ -f "$D/ict-random/train05.obj.gz" ]; then
  [ -f "$H/sculpted-train16-jawsmile.obj" ] || sh bench/make_testheads.sh "$H" "$D" >/dev/null || exit 1
  # mk NAME KIND SOURCE [make_testhead.py options]: a head made here, once.
  mk() {
    n=$1 k=$2 s=$3; shift 3
    [ -f "$H/$n.obj" ] || python3 tools/data/make_testhead.py "$k" "$D/ict-random/$s.obj.gz" \
        "$I/vertex_indices.json" "$H/$n.obj" "$H/$n.json" --neutral "$I/generic_neutral_mesh.obj" "$@" \
        || exit 1
  }
  for s in train05 train16; do
    mk "head-$s-y-35p0" head "$s" --yaw -35
    mk "head-$s-y0p-15" head "$s" --pitch -15
    mk "head-$s-blink" head "$s" --shape "$I/eyeBlink_L.obj" --shape "$I/eyeBlink_R.obj"
    mk "head-$s-smile" head "$s" --shape "$I/mouthSmile_L.obj" --shape "$I/mouthSmile_R.obj"
  done
  mk head-train05-x1e-3 head train05 --scale 0.001
  mk head-train05-x100 head train05 --scale 100
  mk head-train05-inch head train05 --scale 0.3937007874   # the source is in cm
  for f in "$H"/*.obj; do b=${f##*/}; add "${b%.obj}" "$f"; done
elif [ "$MADE" = 1 ]; then
  echo "smilegallery: $I/vertex_indices.json or $D/ict-random is absent: no made heads" >&2
fi

# fig JSON: "detector score min_confidence rms_closest max_closest mask_vs_found
# valid_samples", the lengths over the eye distance
fig() {
  python3 - "$1" <<'EOF'
import json, sys
try:
    j = json.load(open(sys.argv[1]))
    lm = j["landmarks"]
    e = lm["eye_distance"]
    errs = [lm[k]["mask_error"] for k in ("right_eye", "left_eye", "right_mouth", "left_mouth")]
    worst = "%.3f" % max(errs) if None not in errs else "n/a"
    if not e:
        # The found eyes lie in openings (no surface there): fit --json gives null for the
        # eye distance and the errors; take the mask's eye points' distance for rms_closest.
        a, b = lm["right_eye"]["mask_xyz"], lm["left_eye"]["mask_xyz"]
        e = sum((p - q) ** 2 for p, q in zip(a, b)) ** 0.5
        worst = "n/a"
    conf = min(lm.get("confidence") or [float("nan")])
    print("%s %.2f %.3f %.4f %.3f %s %d" % (lm.get("detector", "-"), lm.get("score", float("nan")), conf,
                                             j["rms_closest"] / e, j["max_closest"] / e, worst, j["points"]))
except Exception:
    print("- - - - - - -")
EOF
}

TSV=$OUT/gallery.tsv
printf 'head\tfit\tfriendly\tneutral\tdetector\tscore\tconf_min\trms_closest\tmax_closest\tmask_vs_found\tsamples\tfit_s\n' >"$TSV"
N=$(wc -l <"$LIST") k=0
while IFS="$(printf '\t')" read -r n m opts; do
  k=$((k + 1))
  o=$OUT/$n
  rm -f "$o.fsm" "$o.json" "$o-friendly.png" "$o-neutral.png" "$o-overlay.png" "$o-34.png" "$o-strip.png"
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$FR" fit "$m" -o "$o.fsm" $opts --json --quiet >"$o.json" 2>"$o.fit.err" </dev/null
  rf=$?
  t1=$(date +%s.%N)
  "$FR" render "$o.fsm" --expr friendly -o "$o-friendly.png" --quiet </dev/null 2>>"$o.fit.err"
  rr=$?
  "$FR" render "$o.fsm" --expr neutral -o "$o-neutral.png" --quiet </dev/null 2>>"$o.fit.err"
  rn=$?
  "$FR" render "$o.fsm" --expr friendly --view three-quarter -o "$o-34.png" --quiet </dev/null 2>/dev/null
  # shellcheck disable=SC2086
  if "$FR" import "$m" -o "$o.fsg" $opts --quiet </dev/null >/dev/null 2>&1 &&
     "$FR" render "$o.fsm" --scan "$o.fsg" -o "$o-scan.png" --quiet </dev/null 2>/dev/null; then
    composite -blend 50 "$o-neutral.png" "$o-scan.png" "$o-overlay.png"
  fi
  rm -f "$o.fsg" "$o-scan.png"
  # shellcheck disable=SC2046
  set -- $(fig "$o.json")
  s=$(echo "$t0 $t1" | awk '{ printf "%.1f", $2 - $1 }')
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$n" $rf $rr $rn "$1" "$2" "$3" "$4" "$5" "$6" "$7" "$s" >>"$TSV"
  echo "smilegallery: $k/$N $n: fit $rf, friendly $rr, neutral $rn, $1 score $2, rms_closest $4, max_closest $5, mask vs found $6 eye distances, $7 samples, ${s} s" >&2
  a=
  for v in overlay neutral friendly 34; do
    l=$v; [ "$v" = 34 ] && l=three-quarter
    if [ -f "$o-$v.png" ]; then a="$a -label $l $o-$v.png"; else a="$a -label $l-failed null:"; fi
  done
  # shellcheck disable=SC2086
  montage $a -tile 4x1 -geometry 200x200+2+2 -background white -pointsize 12 \
      -title "$n  fit $rf  rms $4  max $5" "$o-strip.png"
done <"$LIST"

# The sheets, in the list's order.
a='' b=''
while IFS="$(printf '\t')" read -r n m opts; do
  a="$a $OUT/$n-strip.png"
  if [ -f "$OUT/$n-friendly.png" ]; then b="$b -label $n $OUT/$n-friendly.png"; else b="$b -label $n(failed) null:"; fi
done <"$LIST"
[ -n "$a" ] || { echo "smilegallery: no heads" >&2; exit 1; }
# shellcheck disable=SC2086
montage $a -tile 3x -geometry +4+4 -background white "$OUT/sheet.png"
if [ -n "$DOCS" ]; then
  # shellcheck disable=SC2086
  montage $b -trim -tile 10x -geometry 108x100+1+1 -background white -pointsize 8 png:- |
      convert png:- -depth 8 -colors 64 "PNG8:$DOCS" || exit 1
fi
awk -F'\t' 'NR > 1 { n++; if ($2 != 0) f++; if ($3 != 0) r++ }
    END { printf "smilegallery: %d heads, %d fits failed, %d friendly renders failed\n", n, f + 0, r + 0 }' "$TSV"
echo "smilegallery: $TSV, $OUT/sheet.png${DOCS:+, $DOCS}"
