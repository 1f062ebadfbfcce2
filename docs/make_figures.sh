#!/bin/sh
# docs/make_figures.sh [FACERENDER] — the pictures of README.md and docs/fitting.md besides
# Fran's five (docs/make_fran_figures.sh): the fit error on Fran and on the ICT-FaceKit head
# as colour maps (facerender eval --heatmap, into docs/fit/), and the ICT head fitted and
# posed neutral, friendly, angry and sad (docs/ict/), and the demo's close-up of its mouth
# and eyes fitted plain beside refined (docs/refine.png: demo's ict_refine.png). Nothing is
# picked by hand: each mesh is scanned by the head scanner, the points are found on its
# grid and the fit is pinned on them. Prints each fit's error figures and the top of each colour scale.
# (The clipbench plot, bench/results/clipbench.svg, is clipbench's own --svg output of the
# measured run whose command docs/clipping.md gives.)
set -e
FR=${1:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
mkdir -p docs/fit docs/ict
fitted() { # fitted NAME MESH [IMPORT OPTIONS]: the grid, its points and the pinned fit in $T
  name=$1 mesh=$2; shift 2
  $FR import "$mesh" "$@" -o "$T/$name.fsg"
  $FR landmarks "$T/$name.fsg" -o "$T/$name.fsl" >/dev/null
  $FR fit "$T/$name.fsg" -o "$T/$name.fsm" --landmarks "$T/$name.fsl" >/dev/null
  echo "== $name"
  $FR eval "$T/$name.fsm" "$T/$name.fsg" --landmarks "$T/$name.fsl" --heatmap "docs/fit/heatmap-$name.png"
}
fitted fran data/fran/fran_cut.vtk --texture data/fran/fran_cut.png
fitted ict data/ict/generic_neutral_mesh.obj.gz
for e in neutral friendly angry sad; do
  $FR render "$T/ict.fsm" -o "docs/ict/$e.png" --size 320x320 --expr $e --view three-quarter --background ffffffff
done
# the demo's close-up: the ICT head plain (left) and refined (right), posed friendly
$FR demo -o "$T/demo" --quiet >/dev/null
cp "$T/demo/ict_refine.png" docs/refine.png
