#!/bin/sh
# bench/make_testheads.sh [OUT_DIR] [DATA] — the made heads landmarkbench's fit MESH rows
# measure (its --head MESH): from two random ICT identities (DATA/ict-random train05 and
# train16), by tools/data/make_testhead.py, each with its true points beside it as NAME.json:
#   bust-SRC        shoulders and chest below the neck, eyes closed (ICT eyeBlink_L + _R),
#                   in units of 1/37.3 cm
#   bustopen-SRC    the same with the eyes open
#   sculpted-SRC    skin only, eye openings as holes, smiling (mouthSmile_L + _R), no
#                   shoulders, in units of 1/0.0123 cm
#   sbust-SRC       the sculpted head on shoulders, in units of 1/2.54 cm
#   bust-SRC-yYpP, sculpted-SRC-yYpP   turned Y degrees and pitched P degrees:
#                   (25, 10), (-25, -10), (35, 0), (0, 15)
# Then: build/landmarkbench --no-detectors --heads 0 --data DATA $(for f in OUT_DIR/*.obj;
# do printf ' --head %s' "$f"; done). OUT_DIR defaults to /tmp/testheads, DATA to
# ../shared/data. Run from the top of the source tree.
set -e
G=${1:-/tmp/testheads} D=${2:-../shared/data}
I=$D/ict V=$I/vertex_indices.json
[ -f "$V" ] || { echo "make_testheads: $V is absent" >&2; exit 1; }
mkdir -p "$G"
blink="--shape $I/eyeBlink_L.obj --shape $I/eyeBlink_R.obj"
smile="--shape $I/mouthSmile_L.obj --shape $I/mouthSmile_R.obj"
mk() { python3 tools/data/make_testhead.py "$@" --neutral "$I/generic_neutral_mesh.obj"; }
for src in train05 train16; do
  S=$D/ict-random/$src.obj.gz
  # shellcheck disable=SC2086
  mk bust "$S" "$V" "$G/bust-$src.obj" "$G/bust-$src.json" --scale 37.3 $blink
  mk bust "$S" "$V" "$G/bustopen-$src.obj" "$G/bustopen-$src.json" --scale 37.3
  # shellcheck disable=SC2086
  mk sculpted "$S" "$V" "$G/sculpted-$src.obj" "$G/sculpted-$src.json" --scale 0.0123 $smile
  # shellcheck disable=SC2086
  mk sculpted-bust "$S" "$V" "$G/sbust-$src.obj" "$G/sbust-$src.json" --scale 2.54 $smile
  for p in "25 10" "-25 -10" "35 0" "0 15"; do
    # shellcheck disable=SC2086
    set -- $p
    tag=y$1p$2
    # shellcheck disable=SC2086
    mk bust "$S" "$V" "$G/bust-$src-$tag.obj" "$G/bust-$src-$tag.json" --scale 37.3 --yaw "$1" --pitch "$2" $blink
    # shellcheck disable=SC2086
    mk sculpted "$S" "$V" "$G/sculpted-$src-$tag.obj" "$G/sculpted-$src-$tag.json" --scale 0.0123 \
        --yaw "$1" --pitch "$2" $smile
  done
done
