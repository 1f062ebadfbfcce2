#!/bin/sh
# bench/make_testheads.sh [OUT_DIR] [DATA] [SRC ...] — the made heads landmarkbench's fit
# MESH rows measure (its --head MESH): from random ICT identities (DATA/ict-random/SRC,
# default train05 and train16), by tools/data/make_testhead.py, each with its true points
# beside it as NAME.json:
#   bust-SRC        shoulders and chest below the neck, eyes closed (ICT eyeBlink_L + _R),
#                   in units of 1/37.3 cm
#   bustopen-SRC    the same with the eyes open, in units of 1/0.01 cm
#   sculpted-SRC    skin only, eye openings as holes, smiling (mouthSmile_L + _R), no
#                   shoulders, in units of 1/0.0123 cm
#   sbust-SRC       the sculpted head on shoulders, in units of 1/2.54 cm
#   bust-SRC-yYpP   the closed-eyed bust in mm, and sbust-SRC-yYpP the sculpted bust in
#                   units of 1/1000 cm, turned Y degrees and pitched P degrees: (25, 10),
#                   (-25, -10), (35, 0), (-35, 0), (0, 15), (0, -15), (-30, 12)
#   head-SRC-jaw    the whole head with its mouth open (ICT jawOpen: teeth and tongue
#                   inside), in units of 1/3.3 cm; sculpted-SRC-jaw the same mouth open
#                   as a hole into the skull (nothing inside), in units of 1/0.05 cm
#   head-SRC-jawsmile, sculpted-SRC-jawsmile  an open smile (jawOpen at 0.6 with
#                   mouthSmile_L + _R), in cm and in units of 1/25.4 cm
#                   (the open mouths also get NAME.p68.json: all 68 true points, for
#                   tests/tools/mouth_trim.py)
# Then: build/landmarkbench --no-detectors --made-only --data DATA $(for f in OUT_DIR/*.obj;
# do printf ' --head %s' "$f"; done). OUT_DIR defaults to /tmp/testheads, DATA to
# ../shared/data. Run from the top of the source tree.
set -e
G=${1:-/tmp/testheads} D=${2:-../shared/data}
if [ $# -gt 2 ]; then shift 2; else set -- train05 train16; fi
I=$D/ict V=$I/vertex_indices.json
[ -f "$V" ] || { echo "make_testheads: $V is absent" >&2; exit 1; }
mkdir -p "$G"
blink="--shape $I/eyeBlink_L.obj --shape $I/eyeBlink_R.obj"
smile="--shape $I/mouthSmile_L.obj --shape $I/mouthSmile_R.obj"
jaw="--shape $I/jawOpen.obj"
jawsmile="--shape $I/jawOpen.obj:0.6 $smile"
mk() { python3 tools/data/make_testhead.py "$@" --neutral "$I/generic_neutral_mesh.obj"; }
for src in "$@"; do
  S=$D/ict-random/$src.obj.gz
  # shellcheck disable=SC2086
  mk bust "$S" "$V" "$G/bust-$src.obj" "$G/bust-$src.json" --scale 37.3 $blink
  mk bust "$S" "$V" "$G/bustopen-$src.obj" "$G/bustopen-$src.json" --scale 0.01
  # shellcheck disable=SC2086
  mk sculpted "$S" "$V" "$G/sculpted-$src.obj" "$G/sculpted-$src.json" --scale 0.0123 $smile
  # shellcheck disable=SC2086
  mk sculpted-bust "$S" "$V" "$G/sbust-$src.obj" "$G/sbust-$src.json" --scale 2.54 $smile
  # shellcheck disable=SC2086
  mk head "$S" "$V" "$G/head-$src-jaw.obj" "$G/head-$src-jaw.json" --scale 3.3 $jaw \
      --points68 "$G/head-$src-jaw.p68.json"
  # shellcheck disable=SC2086
  mk sculpted "$S" "$V" "$G/sculpted-$src-jaw.obj" "$G/sculpted-$src-jaw.json" --scale 0.05 $jaw \
      --points68 "$G/sculpted-$src-jaw.p68.json"
  # shellcheck disable=SC2086
  mk head "$S" "$V" "$G/head-$src-jawsmile.obj" "$G/head-$src-jawsmile.json" $jawsmile \
      --points68 "$G/head-$src-jawsmile.p68.json"
  # shellcheck disable=SC2086
  mk sculpted "$S" "$V" "$G/sculpted-$src-jawsmile.obj" "$G/sculpted-$src-jawsmile.json" --scale 25.4 $jawsmile \
      --points68 "$G/sculpted-$src-jawsmile.p68.json"
  for p in "25 10" "-25 -10" "35 0" "-35 0" "0 15" "0 -15" "-30 12"; do
    y=${p% *} q=${p#* }
    tag=y${y}p$q
    # shellcheck disable=SC2086
    mk bust "$S" "$V" "$G/bust-$src-$tag.obj" "$G/bust-$src-$tag.json" --scale 10 --yaw "$y" --pitch "$q" $blink
    # shellcheck disable=SC2086
    mk sculpted-bust "$S" "$V" "$G/sbust-$src-$tag.obj" "$G/sbust-$src-$tag.json" --scale 1000 \
        --yaw "$y" --pitch "$q" $smile
  done
done
