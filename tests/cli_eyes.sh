#!/bin/sh
# tests/cli_eyes.sh — `fit MESH`'s eye trims from dlib's lid points (tools/fit_eyes.c), on the
# shipped ICT-FaceKit generic head (data/ict/generic_neutral_mesh.obj.gz, its eyes open), against
# the model's own lid vertices (tests/data/ict_landmark_vertices.json: iBUG 36-41, 42-47) placed
# on the fitted mask by tests/tools/eye_trim.py (its own B-spline evaluation and closest point,
# not facerender's); and a mask without eye trims (a closed eye's) through every consumer.
. "$(dirname "$0")/cli_lib.sh"
if ! $FR landmarks --help | grep -q 'dlib when its model is installed'; then
  echo "skip eye_trims (this facerender has no dlib: the eyes keep the canonical trims)"
  exit 0
fi
if [ ! -r "${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}" ]; then
  echo "skip eye_trims (libdlib-data: the 68-point model is not installed)"
  exit 0
fi
if [ -n "$FSP_SANITIZED" ] || ! command -v python3 >/dev/null; then
  echo "skip eye_trims (under the sanitizers a 200 x 200 fit is too slow; or no python3)"
  exit 0
fi
G=data/ict/generic_neutral_mesh.obj.gz V=tests/data/ict_landmark_vertices.json
$FR fit "$G" -o "$T/g.fsm" --json --quiet >"$T/g.json" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && ok fit_generic_head || { no "fit_generic_head (exit $rc)"; sed 's/^/  /' "$T/err"; exit 0; }
grep -q '"eye_trim": {"right_eye": "lids", "left_eye": "lids"}' "$T/g.json" && ! grep -q eye_trim_note "$T/g.json" &&
  ok fit_open_eyes_say_their_trims_follow_the_lids ||
  no "fit_open_eyes_say_their_trims_follow_the_lids ($(grep -o '"eye_[a-z_]*": {[^}]*}' "$T/g.json" | tr '\n' ' '))"
# The model's lid points against the trims: the lids' middles (37, 38, 40, 41, 43, 44, 46, 47)
# inside or within 0.10 knot spans of the outline (about 0.03 eye distances: the eyes are 3
# spans apart), the corners within 0.5 (dlib's outer corners fall short of the model's outer
# canthus vertex), and the hole beyond the opening (the hexagon of the six model points) at
# most half the opening's area. The canonical ellipses, 2.2-2.6 times the opening, cut 90-105 %
# of it beyond on this head; a trim left canonical fails here.
if python3 tests/tools/eye_trim.py --areas "$T/g.fsm" "$T/g.json" "$G" "$V" >"$T/lids" 2>"$T/err"; then
  awk '$1 == "areas" { if (!($5 <= 0.5)) bad = bad " " $2 " cuts " $5 " beyond"; n++; next }
       { out = $2 == "outside" ? $3 : 0 }
       $2 == "nohole" { bad = bad " " $1 " no hole" }
       ($1 == 36 || $1 == 39 || $1 == 42 || $1 == 45) && out > 0.5 { bad = bad " " $1 " " out " out" }
       $1 != 36 && $1 != 39 && $1 != 42 && $1 != 45 && out > 0.10 { bad = bad " " $1 " " out " out" }
       END { if (NR != 14 || n != 2) bad = bad " " NR " lines"; if (bad != "") { print bad; exit 1 } }' "$T/lids" >"$T/bad" &&
    ok fit_open_eye_trims_hold_the_model_lids ||
    no "fit_open_eye_trims_hold_the_model_lids (knot spans:$(cat "$T/bad"))"
else
  no "fit_open_eye_trims_hold_the_model_lids (eye_trim.py failed)"; sed 's/^/  /' "$T/err"
fi
# The mouth is closed: its trim stays the canonical lens, byte for byte the synthetic fit's.
$FR synth -o "$T/syn.fsg" && $FR fit "$T/syn.fsg" -o "$T/syn.fsm" --param chord --quiet >/dev/null
mouth() { awk '/^trim mouth / { n = $3; print; next } n > 0 { print; n-- }' "$1"; }
mouth "$T/syn.fsm" >"$T/m.syn"
mouth "$T/g.fsm" >"$T/m.g"
[ -s "$T/m.syn" ] && cmp -s "$T/m.syn" "$T/m.g" && ok fit_closed_mouth_trim_unchanged_by_the_eyes ||
  no fit_closed_mouth_trim_unchanged_by_the_eyes
# A grid fitted without detection keeps the canonical eyes and says so.
$FR fit "$T/syn.fsg" -o "$T/syn2.fsm" --param chord --json --quiet >"$T/syn.json" &&
  grep -q '"eye_trim": {"right_eye": "canonical", "left_eye": "canonical"}' "$T/syn.json" &&
  [ "$(grep -c '^trim .*_eye 40$' "$T/syn2.fsm")" -eq 2 ] && ok fit_without_detection_keeps_the_canonical_eyes ||
  no fit_without_detection_keeps_the_canonical_eyes
# A mask whose eyes are closed has no eye trims: every consumer takes it. Made here from the
# generic head's mask by leaving its eye trims out (the file's own syntax: a trim line and its
# points); the renderer draws it (no pixel of the background where the eyes were, which the
# open mask shows through its holes), the exporters write it, the engine's tessellator runs
# on it.
awk '/^trim (right|left)_eye / { skip = $3; next } skip > 0 { skip--; next } { print }' "$T/g.fsm" >"$T/closed.fsm"
[ "$(grep -c '^trim ' "$T/closed.fsm")" -eq 1 ] && ok closed_eyes_mask_has_the_mouth_trim_alone ||
  no closed_eyes_mask_has_the_mouth_trim_alone
for f in obj ply gltf; do
  check "export_closed_eyes_mask_$f" $FR export "$T/closed.fsm" -o "$T/closed.$f"
done
check render_closed_eyes_mask $FR render "$T/closed.fsm" --expr friendly --background ffffffff --size 128x128 -o "$T/closed.png"
check render_open_eyes_mask $FR render "$T/g.fsm" --expr friendly --background ffffffff --size 128x128 -o "$T/open.png"
if [ -x "${BUILD:-build}/pngpix" ]; then
  # pixels of the eyes' band (rows 40-64 of 128) that are not the white background: the
  # closed mask draws skin where the open one shows the background through its eye holes
  skin() { "${BUILD:-build}/pngpix" "$1" 0 40 128 64 0 | wc -l; }
  a=$(skin "$T/open.png") b=$(skin "$T/closed.png")
  [ "$a" -gt 0 ] && [ "$b" -gt "$a" ] && ok "render_closed_eyes_show_skin_where_open_ones_show_holes (skin pixels $a -> $b)" ||
    no "render_closed_eyes_show_skin_where_open_ones_show_holes (skin pixels $a -> $b)"
fi
if [ -x "${BUILD:-build}/enginebench" ]; then
  check engine_runs_closed_eyes_mask "${BUILD:-build}/enginebench" --frames 2 --mask "$T/closed.fsm"
fi
exit 0
