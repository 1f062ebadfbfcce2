#!/bin/sh
# tests/cli_bust.sh — `facerender fit MESH` on a head as users bring them: a sculpted bust
# (tests/data/sculpted_bust.obj.gz: shoulders below the neck, so the mesh's extent is the
# shoulders'; eye openings that are holes; smiling; no texture; units of 1/2.54 cm), made
# from an ICT-FaceKit random identity by tools/data/make_testhead.py. The truth is the
# source head's own landmark vertices carried with the mesh (tests/data/sculpted_bust.json,
# mesh coordinates): the mask's surface at the Greville values of the four control points
# the points are pinned to, taken back to the mesh's coordinates by the frame `fit --json`
# reports, lies within 0.10 eye distances of each true point (the target users are
# promised), and rms_closest within 0.02 eye distances.
. "$(dirname "$0")/cli_lib.sh"
if ! $FR landmarks --help | grep -q 'dlib when its model is installed'; then
  echo "skip fit_sculpted_bust (this facerender has no dlib; the geometric detector is not promised on busts)"
  exit 0
fi
if [ ! -r "${FSP_DLIB_MODEL:-/usr/share/dlib/shape_predictor_68_face_landmarks.dat}" ]; then
  echo "skip fit_sculpted_bust (libdlib-data: the 68-point model is not installed)"
  exit 0
fi
if [ -n "$FSP_SANITIZED" ]; then
  echo "skip fit_sculpted_bust (under the sanitizers: a 200 x 200 fit of a 14 000-vertex mesh is too slow)"
  exit 0
fi
gzip -dc tests/data/sculpted_bust.obj.gz >"$T/bust.obj"
$FR fit "$T/bust.obj" -o "$T/bust.fsm" --json --quiet >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 0 ] && ok fit_sculpted_bust || { no "fit_sculpted_bust (exit $rc)"; sed 's/^/  /' "$T/err"; exit 0; }
# Its found eyes lie in the eye openings, where no scan sample is: the JSON says their scan
# position, the eye distance and the errors are not known (null), never 0; the mouth
# corners, on the skin, keep their scan position.
grep -q '"eye_distance": null' "$T/out" &&
  grep -q '"right_eye": {"row": [-0-9.e+]*, "col": [-0-9.e+]*, "xyz": null, "mask_xyz": \[[^]]*\], "mask_error": null}' "$T/out" &&
  grep -q '"right_mouth": {"row": [-0-9.e+]*, "col": [-0-9.e+]*, "xyz": \[[-0-9.e+]*, [-0-9.e+]*, [-0-9.e+]*\], "mask_xyz": \[[^]]*\], "mask_error": null}' "$T/out" &&
  ok fit_json_says_null_for_points_over_an_opening ||
  no "fit_json_says_null_for_points_over_an_opening ($(grep -o '"eye_distance": [^,]*' "$T/out"))"
# shellcheck disable=SC2046
set -- $(mask_errors "$T/out" tests/data/sculpted_bust.json)
# measured on the code of 24 December 2026 (dlib's points, the defaults): rms_closest 0.0095,
# the mask's points 0.068 0.073 0.027 0.027 eye distances; the bounds are the targets
echo "  rms_closest $1, the mask points $2 $3 $4 $5 (eye distances)"
awk -v r="$1" -v w="$6" 'BEGIN { exit !(r > 0 && r <= 0.02 && w > 0 && w <= 0.10) }' &&
  ok fit_sculpted_bust_puts_the_features_on_the_true_points ||
  no "fit_sculpted_bust_puts_the_features_on_the_true_points (rms_closest $1 eye distances; the mask's points $2 $3 $4 $5: worst $6, want <= 0.10)"
# The same bust pitched about the mesh's x axis (a scan taken looking down at the face, or
# up): the head frame's z follows the face, its rise within 3 degrees of the pitch given
# (the rotation below; the import's pitch estimate spreads about 2 degrees over upright
# identities). Pitched 12 degrees face down the old estimate, whose mouth-to-eyes line
# took the eyes' depth from the openings, rose -5.2 degrees.
for b in 12 -12; do
  awk -v b="$b" 'BEGIN { a = b * 3.14159265358979 / 180; c = cos(a); s = sin(a) }
    /^v / { printf "v %.6f %.6f %.6f\n", $2, c * $3 - s * $4, s * $3 + c * $4; next } { print }' \
    "$T/bust.obj" >"$T/pitched.obj"
  if $FR fit "$T/pitched.obj" -o "$T/pitched.fsm" --json --quiet >"$T/pout" 2>"$T/err"; then
    rise=$(awk '{ js = js $0 } END { s = substr(js, index(js, "\"frame\": {")); s = substr(s, index(s, "\"z\": [") + 6)
                 split(substr(s, 1, index(s, "]") - 1), Z, ", "); z = Z[2] + 0
                 printf "%.2f", atan2(z, sqrt(1 - z * z)) * 180 / 3.14159265358979 }' "$T/pout")
    awk -v r="$rise" -v b="$b" 'BEGIN { d = r + b; exit !(d >= -3 && d <= 3) }' &&
      ok "fit_pitched_bust_frame_follows_the_face ($b degrees: rises $rise)" ||
      no "fit_pitched_bust_frame_follows_the_face (pitched $b degrees face down: the frame's z rises $rise degrees, want $((-b)) +- 3)"
  else
    no "fit_pitched_bust_frame_follows_the_face (pitched $b: exit $?)"; sed 's/^/  /' "$T/err"
  fi
done
# ---- open mouths ----
# The bust's mouth is closed (it smiles): its import left no sample out.
grep -q '"cavity": 0' "$T/out" && ok fit_closed_mouth_leaves_no_sample_out ||
  no "fit_closed_mouth_leaves_no_sample_out ($(grep -o '"cavity": [0-9]*' "$T/out"))"
# and keeps the canonical mouth trim: the same trim, byte for byte, as a grid's fit (no
# detection, no 68 points) writes (its eye trims follow its lids: cli_eyes.sh).
mouth_trim() { awk '/^trim mouth / { n = $3; print; next } n > 0 { print; n-- }' "$1"; }
$FR synth -o "$T/syn.fsg" && $FR fit "$T/syn.fsg" -o "$T/syn.fsm" --param chord --quiet >/dev/null &&
  mouth_trim "$T/syn.fsm" >"$T/trims.syn" && mouth_trim "$T/bust.fsm" >"$T/trims.bust" && [ -s "$T/trims.syn" ] &&
  grep -q '"mouth_trim": "canonical"' "$T/out" && cmp -s "$T/trims.syn" "$T/trims.bust" &&
  ok fit_closed_mouth_keeps_the_canonical_trim ||
  no "fit_closed_mouth_keeps_the_canonical_trim ($(grep -o '"mouth_trim[^,}]*' "$T/out"))"
# On the shared ICT-FaceKit meshes (skipped, saying so, when ../shared/data is absent): a
# random identity as it comes, whose neutral lips are parted by a slit that shows its teeth
# in a few samples, is a closed mouth too; the same identity with its jaw open (jawOpen)
# and its mouth a hole into the skull (nothing inside: the grid sees the back of the head
# about an eye distance behind the lips) leaves those samples out, and its fit meets the
# targets: rms_closest <= 0.02, the mask's points within 0.10 of the true ones.
D=${FSP_SHARED_DATA:-}
[ -n "$D" ] || for c in ../shared/data ../../shared/data; do [ -d "$c/ict" ] && { D=$c; break; }; done
if [ -z "$D" ] || [ ! -f "$D/ict-random/train03.obj.gz" ] || ! command -v python3 >/dev/null; then
  echo "skip open_mouth (no ../shared/data/ict-random or no python3)"
  exit 0
fi
$FR import "$D/ict-random/train07.obj.gz" -o "$T/slit.fsg" --quiet >"$T/iout" 2>"$T/err" && ! grep -q "open mouth" "$T/iout" &&
  ok import_lips_parted_by_a_slit_leave_no_sample_out ||
  no "import_lips_parted_by_a_slit_leave_no_sample_out ($(grep "open mouth" "$T/iout"))"
if python3 tools/data/make_testhead.py sculpted "$D/ict-random/train03.obj.gz" "$D/ict/vertex_indices.json" \
     "$T/jaw.obj" "$T/jaw.json" --scale 0.05 --shape "$D/ict/jawOpen.obj" \
     --neutral "$D/ict/generic_neutral_mesh.obj" --points68 "$T/jaw68.json" 2>"$T/err"; then
  $FR fit "$T/jaw.obj" -o "$T/jaw.fsm" --json --quiet >"$T/jout" 2>"$T/err"; rc=$?
  n=$(sed -n 's/.*"cavity": \([0-9]*\).*/\1/p' "$T/jout")
  [ $rc -eq 0 ] && [ "${n:-0}" -gt 20 ] && ok "fit_open_mouth_leaves_the_samples_behind_the_lips_out ($n)" ||
    no "fit_open_mouth_leaves_the_samples_behind_the_lips_out (exit $rc, cavity ${n:-none})"
  # shellcheck disable=SC2046
  set -- $(mask_errors "$T/jout" "$T/jaw.json")
  echo "  open mouth: rms_closest $1, the mask points $2 $3 $4 $5 (eye distances)"
  awk -v r="$1" -v w="$6" 'BEGIN { exit !(r > 0 && r <= 0.02 && w > 0 && w <= 0.10) }' &&
    ok fit_open_mouth_meets_the_targets ||
    no "fit_open_mouth_meets_the_targets (rms_closest $1 eye distances; the mask's points $2 $3 $4 $5: worst $6)"
  # The mask's mouth hole follows the opening: the model's own lip vertices (iBUG 48-67,
  # make_testhead.py --points68), put at their closest points of the fitted mask by
  # tests/tools/mouth_trim.py (its own B-spline evaluation, not facerender's), lie so
  # against the trim: the inner lips' middles (61-63, 65-67) inside it or within 0.10 knot
  # spans of its outline (about 0.03 eye distances: the eyes are 3 spans apart), the inner
  # corners (60, 64, where the opening narrows to the lips' seam) within 0.25, and every
  # point of the outer outline (48-59) outside it. The canonical trim, the middle of the
  # opening, leaves the lower inner lip 0.4-0.6 spans outside and cuts into the outer lips
  # of an open smile (bench/smilegallery.sh's jaw heads).
  grep -q '"mouth_trim": "inner lips"' "$T/jout" && ok fit_open_mouth_says_its_trim_follows_the_inner_lips ||
    no "fit_open_mouth_says_its_trim_follows_the_inner_lips ($(grep -o '"mouth_trim[^,}]*' "$T/jout"))"
  lips_in_trim fit_open_mouth_trim_holds_the_inner_lips_and_not_the_outer "$T/jaw.fsm" "$T/jout" "$T/jaw68.json"
else
  no "open_mouth: make_testhead.py failed"; sed 's/^/  /' "$T/err"
fi
# Where the cut falls. The whole head with its jaw open (teeth and tongue inside, which the
# grid sees, so before the cut the mouth holds almost no missing sample) imported as it
# comes; dlib's 68 points found afresh on the grid written (not the coarse grid's outline
# the cut used) say where the mouth is: the samples left out lie at the mouth (inside the
# outer lips 48-59 or within a sample of them: at least 95 % of the count import prints),
# they are what the inner lips 60-67 open onto (at least 90 % of the samples more than a
# sample inside the inner outline are missing), and the lips between the two outlines are
# kept (at most 5 % of the count missing there).
if python3 tools/data/make_testhead.py head "$D/ict-random/train03.obj.gz" "$D/ict/vertex_indices.json" \
     "$T/hjaw.obj" "$T/hjaw.json" --scale 3.3 --shape "$D/ict/jawOpen.obj" \
     --neutral "$D/ict/generic_neutral_mesh.obj" 2>"$T/err" &&
   $FR import "$T/hjaw.obj" -o "$T/hjaw.fsg" >"$T/hout" 2>"$T/err" &&
   $FR landmarks "$T/hjaw.fsg" --json >"$T/hlm.json" 2>"$T/err"; then
  n=$(sed -n 's/.*open mouth: \([0-9]*\) samples.*/\1/p' "$T/hout")
  if python3 -B -c 'import json, sys
g = open(sys.argv[1]).read().split("\n")
rows, cols = map(int, g[1].split()[1:3])
first = 3 if g[2].startswith("cylinder") else 2
miss = {(i // cols, i % cols) for i in range(rows * cols) if g[first + i].strip() == "nan"}
p = json.load(open(sys.argv[2]))["points68"]
cavity = int(sys.argv[3])
sys.path.insert(0, "tests/tools")
from mouth_cut import inside, off  # even-odd along the column; distance to the outline
outer = [(q[0], q[1]) for q in p[48:60]]
inner = [(q[0], q[1]) for q in p[60:68]]
near = lambda poly, m: inside(poly, *m) or off(poly, *m) <= 1
at_mouth = sum(near(outer, m) for m in miss)
on_lips = sum(near(outer, m) and not near(inner, m) for m in miss)
deep = [(r, c) for r in range(rows) for c in range(cols) if inside(inner, r, c) and off(inner, r, c) > 1]
gone = sum(m in miss for m in deep)
print("  left out %d: %d missing at the mouth, %d on the lips, %d of the %d inside the inner lips"
      % (cavity, at_mouth, on_lips, gone, len(deep)))
sys.exit(not (cavity > 100 and at_mouth >= 0.95 * cavity and len(deep) > 100 and gone >= 0.9 * len(deep)
              and on_lips <= 0.05 * cavity))' "$T/hjaw.fsg" "$T/hlm.json" "${n:-0}"; then
    ok import_open_mouth_leaves_out_what_the_inner_lips_open_onto
  else
    no "import_open_mouth_leaves_out_what_the_inner_lips_open_onto (open mouth: ${n:-none} samples)"
  fi
else
  no "import_open_mouth_leaves_out_what_the_inner_lips_open_onto (the head, its import or its points failed)"
  sed 's/^/  /' "$T/err"
fi
exit 0
