#!/bin/sh
# tools/data/make_template.sh ICT_DIR [OUT]: the registration template of the ICT-FaceKit generic
# neutral head (ICT_DIR/generic_neutral_mesh.obj, the head ict.fau's AUs are learned on): its
# features on the (u, w) lattice under the pinned parameters `fit` gives it at its defaults
# (the points it finds, the 200 x 200 face window), written by `fit --write-template`.
# OUT defaults to data/share/ict.fst. Licence: ICT-FaceKit (data/share/LICENSE-ICT-FaceKit.txt).
set -e
D=${1:?usage: $0 ICT_DIR [OUT]}
OUT=${2:-data/share/ict.fst}
FR=${FACERENDER:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
"$FR" fit "$D/generic_neutral_mesh.obj" -o "$T/generic.fsm" --no-material --param pinned --correct 0 \
  --refine none --write-template "$T/t.fst" --quiet >/dev/null
{ sed -n 1p "$T/t.fst"
  echo "# the ICT-FaceKit generic neutral head's features (tools/data/make_template.sh); licence: LICENSE-ICT-FaceKit.txt"
  sed 1d "$T/t.fst"; } >"$T/out.fst"
mv "$T/out.fst" "$OUT"
echo "wrote $OUT ($(grep -c '^node ' "$OUT") nodes)"
