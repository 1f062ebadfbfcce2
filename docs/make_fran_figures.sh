#!/bin/sh
# docs/make_fran_figures.sh [FACERENDER] — the README's pictures of Fran, the real
# Cyberware scan shipped in data/fran: the scan shaded, and the fitted mask with her
# colour texture posed neutral, friendly, angry and sad (the paper's Figs. 6 and 7), with
# nothing picked by hand.
set -e
FR=${1:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
# No hand work: the head scanner cuts her face window where her points say, the points
# are found again on the 200 x 200 grid and the fit is pinned on them.
$FR import data/fran/fran_cut.vtk --texture data/fran/fran_cut.png -o "$T/fran.fsg"
$FR fit "$T/fran.fsg" -o "$T/fran.fsm" --param pinned --texture-out fran_texture.png
$FR render "$T/fran.fsm" -o docs/fran/scan.png --size 320x320 --scan "$T/fran.fsg" --view three-quarter --background ffffffff
for e in neutral friendly angry sad; do
  $FR render "$T/fran.fsm" -o docs/fran/$e.png --size 320x320 --expr $e --view three-quarter --background ffffffff
done
