#!/bin/sh
# tools/data/learn_ict_au.sh ICT_DIR [FACERENDER] — writes data/share/ict.fau: the AU table
# `facerender au learn` measures from the ICT-FaceKit expression shapes of the generic
# neutral head (MIT licence), L and R apart:
#   browInnerUp -> AU1, browOuterUp -> AU2, browDown -> AU4, cheekSquint -> AU6,
#   mouthSmile -> AU12, mouthFrown -> AU15, jawOpen -> AU26, eyeBlink -> AU45.
# Nothing picked by hand: au learn finds the neutral's characteristic points and measures
# every shape by following the neutral's samples (its defaults: 200 x 200, --sample topology, --smooth 0.1).
# Run from the top of the source tree after `make`:
#     sh tools/data/learn_ict_au.sh ../shared/data/ict
set -e
I=${1:?usage: $0 ICT_DIR [FACERENDER]}
FR=${2:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
args=""
for s in browInnerUp:1 browOuterUp:2 browDown:4 cheekSquint:6 mouthSmile:12 mouthFrown:15 eyeBlink:45; do
  args="$args --shape ${s#*:}L=$I/${s%:*}_L.obj --shape ${s#*:}R=$I/${s%:*}_R.obj"
done
# shellcheck disable=SC2086
"$FR" au learn --neutral "$I/generic_neutral_mesh.obj" $args \
    --shape "26=$I/jawOpen.obj" -o "$T/ict.fau" >&2
{
  sed -n 1p "$T/ict.fau"
  echo "# AUs learned by facerender au learn from the ICT-FaceKit expression shapes of the"
  echo "# generic neutral head (ICT-FaceKit, MIT licence: LICENSE-ICT-FaceKit.txt beside it); written by"
  echo "# tools/data/learn_ict_au.sh. Displacements in face-frame units (eye distance) at"
  echo "# intensity 1; x towards the subject's left, y up, z out of the face."
  echo "# browInnerUp -> 1L/1R, browOuterUp -> 2L/2R, browDown -> 4L/4R, cheekSquint -> 6L/6R,"
  echo "# mouthSmile -> 12L/12R, mouthFrown -> 15L/15R, jawOpen -> 26, eyeBlink -> 45L/45R."
  echo "# Nothing picked by hand: the neutral's points found by the detector, every shape"
  echo "# followed at the neutral's samples (au learn's defaults: 200 x 200, --sample topology, --smooth 0.1)."
  echo "# Expressions: those of default.fau whose AUs are all here."
  sed -n '2,$p' "$T/ict.fau"
} >data/share/ict.fau
