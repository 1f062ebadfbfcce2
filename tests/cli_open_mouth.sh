#!/bin/sh
# tests/cli_open_mouth.sh — the open-mouth path on a head the project ships
# (tests/data/open_mouth.obj.gz: an ICT-FaceKit random identity's skin with its jaw open,
# the mouth a hole into the skull and the eye openings holes, in metres; made by
# tools/data/make_testhead.py, tests/data/README.md). The truth is the source head's own
# landmark vertices carried with the mesh (open_mouth.json: the eye centres, mouth corners
# and eye distance; open_mouth.p68.json: all 68, the inner lips 60-67 among them), never
# what facerender detects:
#   - import leaves out the samples seen through the opening, says how many, and keeps the
#     lips (tests/tools/mouth_cut.py puts the true lips on the grid);
#   - fit MESH says "mouth_trim": "inner lips", its trim holds the true inner lips and not
#     the outer ones (tests/tools/mouth_trim.py, its own B-spline evaluation), and it meets
#     the targets: rms_closest <= 0.02, the mask's points within 0.10 eye distances;
#   - render --expr friendly draws the opening as a hole (tests/tools/mouth_hole.py, the
#     true inner lips projected by its own copy of the renderer's camera).
# The guards of tools/fit_mouth.c that a head does not reach (inner lips out of order or
# crossing, a point off the surface) are test_fit_mouth's.
. "$(dirname "$0")/cli_lib.sh"
if ! $FR landmarks --help | grep -q 'dlib when its model is installed'; then
  echo "skip open_mouth (this facerender has no dlib: the cut and the trim follow dlib's 68 points)"
  exit 0
fi
if [ ! -r "${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}" ]; then
  echo "skip open_mouth (libdlib-data: the 68-point model is not installed)"
  exit 0
fi
if ! command -v python3 >/dev/null; then
  echo "skip open_mouth (no python3 for the independent checks)"
  exit 0
fi
PNGPIX=${BUILD:-build}/pngpix
P68=tests/data/open_mouth.p68.json
gzip -dc tests/data/open_mouth.obj.gz >"$T/head.obj"

# ---- import: the samples seen through the opening left out ----
# The grid sees the inside of the skull through the opening. Measured on the code of 25
# December 2026: 47 samples left out, all 526 samples more than a sample inside the true
# inner lips missing (so at least 479 of them, 91 %, were missing before the cut: the
# mesh's own gap), 680 of the 686 samples on the lips kept. What the opening shows here
# lies about an eye distance behind the lips, so a cut five times as shallow leaves the
# same samples out: how deep the cut reaches is test_scan's and, with ../shared/data,
# cli_bust.sh's whole head with its teeth.
if $FR import "$T/head.obj" -o "$T/head.fsg" >"$T/imp" 2>"$T/err"; then
  n=$(sed -n 's/^  open mouth: \([0-9]*\) samples seen through it (behind the lips) left out$/\1/p' "$T/imp")
  [ "${n:-0}" -gt 20 ] && ok "import_open_mouth_says_what_it_left_out ($n samples)" ||
    no "import_open_mouth_says_what_it_left_out (no report line, or ${n:-no} samples)"
  if python3 tests/tools/mouth_cut.py "$T/head.fsg" "$T/imp" "$P68" >"$T/cut" 2>"$T/err"; then
    echo "  $(cat "$T/cut")"
    # shellcheck disable=SC2046
    set -- $(cat "$T/cut")
    awk -v o="$4" -v m="$6" -v l="$8" -v k="${10}" \
        'BEGIN { exit !(o > 100 && m >= 0.98 * o && l > 100 && k >= 0.9 * l) }' &&
      ok import_open_mouth_leaves_out_the_opening_and_keeps_the_lips ||
      no "import_open_mouth_leaves_out_the_opening_and_keeps_the_lips ($(cat "$T/cut"))"
  else
    no "import_open_mouth_leaves_out_the_opening_and_keeps_the_lips (mouth_cut.py failed)"; sed 's/^/  /' "$T/err"
  fi
else
  no "import_open_mouth (exit $?)"; sed 's/^/  /' "$T/err"
fi

# ---- fit MESH: the trim through the inner lips, the targets ----
# Under the sanitizers the import above (its dlib views and the cut: 3.7 s of CPU there) is
# what runs: the fit would add 8.8 s of CPU (1.7 s in the plain pass) and the renders 1.5,
# for paths the sanitizer pass runs elsewhere (fit MESH with dlib in cli_fit and
# cli_landmarks, fit_mouth.c's trim in test_fit_mouth, the trim holes in test_render).
if [ -n "$FSP_SANITIZED" ]; then
  echo "skip fit_open_mouth (under the sanitizers: the fit and the renders are the plain pass's)"
  exit 0
fi
$FR fit "$T/head.obj" -o "$T/head.fsm" --json --quiet >"$T/fit.json" 2>"$T/err"; rc=$?
if [ $rc -ne 0 ]; then
  no "fit_open_mouth (exit $rc)"; sed 's/^/  /' "$T/err"
  exit 0
fi
ok fit_open_mouth
# the fit's own import made the same cut
c=$(sed -n 's/.*"cavity": \([0-9]*\).*/\1/p' "$T/fit.json")
[ -n "$c" ] && [ "$c" = "${n:-}" ] && ok "fit_open_mouth_reports_the_imports_cut ($c)" ||
  no "fit_open_mouth_reports_the_imports_cut (fit: ${c:-none}, import: ${n:-none})"
grep -q '"mouth_trim": "inner lips"' "$T/fit.json" && ok fit_open_mouth_says_its_trim_follows_the_inner_lips ||
  no "fit_open_mouth_says_its_trim_follows_the_inner_lips ($(grep -o '"mouth_trim[^,}]*' "$T/fit.json" | tr '\n' ' '))"
# shellcheck disable=SC2046
set -- $(mask_errors "$T/fit.json" tests/data/open_mouth.json)
# measured on the code of 25 December 2026: rms_closest 0.0092, the mask's points 0.046
# 0.071 0.083 0.083 eye distances; the bounds are the targets
echo "  rms_closest $1, the mask points $2 $3 $4 $5 (eye distances)"
awk -v r="$1" -v w="$6" 'BEGIN { exit !(r > 0 && r <= 0.02 && w > 0 && w <= 0.10) }' &&
  ok fit_open_mouth_meets_the_targets ||
  no "fit_open_mouth_meets_the_targets (rms_closest $1 eye distances; the mask's points $2 $3 $4 $5: worst $6, want <= 0.10)"
# The true lip points at their closest points of the fitted mask, against its trim: the
# inner lips' middles (61-63, 65-67) inside it or within 0.10 knot spans of its outline
# (about 0.03 eye distances: the eyes are 3 spans apart), the inner corners (60, 64, where
# the opening narrows to the lips' seam) within 0.25, every point of the outer outline
# (48-59) outside it. Measured: the upper inner lip 0.057-0.069 spans outside, the lower
# one and the corners inside, the outer outline 0.15-0.70 spans outside; the canonical trim
# leaves a jaw's lower inner lip 0.4-0.6 spans outside (fitting.md).
lips_in_trim fit_open_mouth_trim_holds_the_inner_lips_and_not_the_outer "$T/head.fsm" "$T/fit.json" "$P68"

# ---- render --expr friendly: the opening is a hole ----
# The posed face drawn 256 x 256 on white with its holes and without (--no-holes); the
# middle of the true inner lips' projected outline (shrunk to 60 % about its centroid)
# must be background with the holes and drawn without them, the outer lip points drawn.
# Measured: 268 of 268 pixels background (the canonical lens in its place leaves 183),
# 268 drawn without the holes, 12 of 12 outer lip points drawn.
S=256
if $FR pose "$T/head.fsm" --expr friendly -o "$T/posed.fsm" >/dev/null 2>"$T/err" &&
   $FR render "$T/head.fsm" --expr friendly --size ${S}x$S --background ffffffff -o "$T/holes.png" 2>"$T/err" &&
   $FR render "$T/head.fsm" --expr friendly --size ${S}x$S --background ffffffff --no-holes -o "$T/solid.png" 2>"$T/err" &&
   "$PNGPIX" "$T/holes.png" 0 0 $S $S 0 >"$T/holes.txt" && "$PNGPIX" "$T/solid.png" 0 0 $S $S 0 >"$T/solid.txt" &&
   python3 tests/tools/mouth_hole.py "$T/head.fsm" "$T/posed.fsm" "$T/fit.json" "$P68" $S \
       "$T/holes.txt" "$T/solid.txt" >"$T/hole" 2>"$T/err"; then
  echo "  $(cat "$T/hole")"
  # shellcheck disable=SC2046
  set -- $(cat "$T/hole")
  awk -v n="$2" -v h="$4" -v s="$6" -v l="$8" 'BEGIN { exit !(n >= 50 && h >= 0.95 * n && s >= 0.95 * n && l == 12) }' &&
    ok render_friendly_open_mouth_is_a_hole ||
    no "render_friendly_open_mouth_is_a_hole ($(cat "$T/hole"))"
else
  no "render_friendly_open_mouth_is_a_hole (pose, render, pngpix or mouth_hole.py failed)"; sed 's/^/  /' "$T/err"
fi
exit 0
