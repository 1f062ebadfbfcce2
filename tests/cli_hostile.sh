#!/bin/sh
# tests/cli_hostile.sh — what a hostile user tries: blend shapes that are no blend shapes,
# outputs that cannot be written (found before any work), failed renames and signals in
# the middle of a write (no partial file, no temporary left), long names, escape sequences
# in input files and names, faults deep in binary data, and one rule each for gzip padding,
# blanks in option values and where --texture-out may write.
. "$(dirname "$0")/cli_lib.sh"
case $FR in /*) FRA=$FR ;; *) FRA=$PWD/$FR ;; esac

$FR synth -o "$T/face.fsg" --rows 40 --cols 40 --landmarks "$T/face.fsl" >/dev/null 2>&1
$FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/face.fsl" >/dev/null 2>&1
[ -s "$T/face.fsm" ] || { no "cli_hostile_setup (synth + fit failed)"; exit 1; }

# ---- blend shapes that are none (au learn) ----------------------------------------------
# The shipped ICT-FaceKit neutral; each bad shape is refused with exit 1, naming the shape.
N=data/ict/generic_neutral_mesh.obj.gz
# Each refusal is a rule about the shape, checked after the neutral's import and fit: the
# neutral is imported at 100 x 100 with the geometric detector (dlib's views, 10 s and more
# a run under the sanitizers, find the points in cli_landmarks and test_detect).
A="--detector geometric --rows 100 --cols 100"
if [ -f "$N" ]; then
  gzip -dc "$N" >"$T/same.obj"
  # one stray vertex moved by 1e100
  awk '/^v / && !d { $2 = $2 + 1e100; d = 1 } { print }' "$T/same.obj" >"$T/stray.obj"
  # the same vertices in another order, the faces as they were
  { grep '^v ' "$T/same.obj" | awk '{ print NR % 7919, $0 }' | sort -n -s -k1,1 | cut -d' ' -f2-
    grep -v '^v ' "$T/same.obj"; } >"$T/perm.obj"
  # the same vertices, each face's corners turned: other faces
  awk '/^f / { t = $2; $2 = $3; $3 = $4; $4 = t } { print }' "$T/same.obj" >"$T/turned.obj"
  # a vertex at the back of the head moved: nothing the face window sees (--sample topology)
  back=$(awk '/^v / { n++; if (n == 1 || $4 < z) { z = $4; b = n } } END { print b }' "$T/same.obj")
  awk -v b="$back" '/^v / { n++; if (n == b) $4 = $4 - 0.5 } { print }' "$T/same.obj" >"$T/back.obj"
  expect au_learn_refuses_a_shape_equal_to_the_neutral 1 "same.obj: moves no vertex" "$T/x.fau" \
    $FR au learn --neutral $N $A --shape "1=$T/same.obj" -o "$T/x.fau"
  expect au_learn_refuses_a_stray_vertex 1 "stray.obj: vertex 0 moves 1e+100, more than 0.25 of the head's size" "$T/x.fau" \
    $FR au learn --neutral $N $A --shape "1=$T/stray.obj" -o "$T/x.fau"
  expect au_learn_refuses_permuted_vertices 1 "perm.obj: vertex [0-9]* moves .*more than 0.25 of the head's size" "$T/x.fau" \
    $FR au learn --neutral $N $A --shape "1=$T/perm.obj" -o "$T/x.fau"
  expect au_learn_refuses_other_faces 1 "turned.obj: triangle 0 joins vertices" "$T/x.fau" \
    $FR au learn --neutral $N $A --shape "1=$T/turned.obj" -o "$T/x.fau"
  expect au_learn_refuses_a_shape_the_face_does_not_see 1 "back.obj: moves nothing the neutral's face window sees" "$T/x.fau" \
    $FR au learn --neutral $N $A --shape "1=$T/back.obj" --sample topology -o "$T/x.fau"
  # A missing shape is found before the neutral is imported: nothing on stdout.
  "$FR" au learn --neutral $N --shape "1=$T/gone.obj" -o "$T/x.fau" >"$T/out" 2>"$T/err"; rc=$?
  [ $rc -eq 1 ] && grep -q 'gone.obj: No such file' "$T/err" && [ ! -s "$T/out" ] && ok au_learn_finds_a_missing_shape_before_any_work \
    || { no "au_learn_finds_a_missing_shape_before_any_work (exit $rc)"; sed 's/^/  /' "$T/out" "$T/err"; }
else
  skip "au_learn_shapes ($N absent)"
fi
# An AU table may not move a control point by more than 100 eye distances: pose then takes
# only what export can write.
printf 'facespline-au 1\nau 12L smile\ncp 8 12 1e97 0 0\n' >"$T/huge.fau"
expect pose_refuses_a_table_with_a_huge_displacement 1 "huge.fau:3: cp dx: 1e+97 is more than 100 face-frame units (eye distances) (value out of range)$" "$T/p.fsm" \
  $FR pose "$T/face.fsm" --au-table "$T/huge.fau" --au 12L=1 -o "$T/p.fsm"
# Each refusal of a table names its file, line and field once, then what is wrong.
au_bad() { # au_bad NAME TABLE-LINE-3 MESSAGE: the whole line pose prints for it
  printf 'facespline-au 1\nau 1 inner\n%s\n' "$2" >"$T/$1.fau"
  expect "pose_names_the_field_once_$1" 1 "^facerender: $T/$1.fau:3: $3\$" "$T/p.fsm" \
    $FR pose "$T/face.fsm" --au-table "$T/$1.fau" --au 1=1 -o "$T/p.fsm"
}
au_bad number 'cp 0 0 abc 0 0' "cp dx: 'abc' is not a number (syntax error)"
au_bad trailing 'cp 0 0 1 0 0 7' "cp: unexpected '7' after the entry (syntax error)"
au_bad column 'cp 0 99 1 0 0' "cp col: 99 is outside 0..15 (value out of range)"
au_bad twice 'au 1 again' "au: AU 1 is defined twice (duplicate definition)"
printf 'facespline-au 1\nau 12L smile\ncp 8 12 100 0 0\n' >"$T/big.fau"
check pose_takes_a_displacement_at_the_bound $FR pose "$T/face.fsm" --au-table "$T/big.fau" --au 12L=10 -o "$T/p.fsm"
check export_writes_what_pose_took $FR export "$T/p.fsm" -o "$T/p.gltf"

# ---- every output and input checked before the work ---------------------------------------
# A malformed mesh shows the order: the output is refused (exit 2) before the mesh is read.
printf 'v 0 0 0\nbad line\n' >"$T/bad.obj"
mkdir "$T/dir"
printf 'facespline-seq 1\nfps 10\nkey 0 neutral\nkey 1 happiness\n' >"$T/seq.fsq"
expect import_refuses_a_folder_as_output_first 2 "dir: exists and is not a regular file" "$T/none" \
  $FR import "$T/bad.obj" -o "$T/dir"
expect import_refuses_an_output_in_a_missing_folder_first 2 "the folder .*nowhere: No such file" "$T/nowhere" \
  $FR import "$T/bad.obj" -o "$T/nowhere/x.fsg"
expect fit_refuses_an_output_in_a_missing_folder 2 "nowhere: No such file" "$T/nowhere" \
  $FR fit "$T/face.fsg" -o "$T/nowhere/x.fsm"
expect fit_refuses_a_texture_out_in_a_missing_folder 2 "nosub: No such file" "$T/tm.fsm" \
  $FR fit "$T/face.fsg" -o "$T/tm.fsm" --texture-out nosub/t.png
expect landmarks_refuses_its_input_as_output 2 "is the input" "$T/none" \
  $FR landmarks "$T/face.fsg" -o "$T/face.fsg"
expect render_refuses_an_output_in_a_missing_folder 2 "nowhere: No such file" "$T/nowhere" \
  $FR render "$T/face.fsm" -o "$T/nowhere/r.png" --size 16x16
expect animate_refuses_frames_in_a_missing_folder 2 "nowhere: No such file" "$T/nowhere" \
  $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/nowhere/f_%d.png" --size 16x16
expect export_refuses_an_output_in_a_missing_folder 2 "nowhere: No such file" "$T/nowhere" \
  $FR export "$T/face.fsm" -o "$T/nowhere/x.obj"

# ---- no partial files: failed renames, signals, long names --------------------------------
# Names up to the folder's limit: the temporary name is never longer than the target's.
L250=$(printf '%0250d' 0 | tr 0 a); L255=$(printf '%0251d' 0 | tr 0 b)
check synth_writes_a_250_byte_name $FR synth -o "$T/$L250.fsg" --rows 8 --cols 8
[ -s "$T/$L250.fsg" ] && ok the_250_byte_name_is_there || no the_250_byte_name_is_there
check synth_writes_a_255_byte_name $FR synth -o "$T/$L255.fsg" --rows 8 --cols 8
[ -s "$T/$L255.fsg" ] && ok the_255_byte_name_is_there || no the_255_byte_name_is_there
expect synth_refuses_a_256_byte_name 2 "longer than the 255 its folder takes" "$T/${L255}x.fsg" \
  $FR synth -o "$T/${L255}x.fsg" --rows 8 --cols 8
no_temp long_names_leave_no_temporary "$T"
# A shell starts a background job with SIGINT ignored, and nohup or setsid leave SIGHUP
# ignored for every child; env --default-signal undoes both.
if env --default-signal=INT,HUP true 2>/dev/null; then DEF="env --default-signal=INT,HUP"; else DEF=""; fi
# kill_in SECONDS PID: a watchdog (its pid in $wd, stopped by done_with), so that a signal
# that is not acted on fails the test rather than hanging it.
kill_in() { ( sleep "$1"; kill -9 "$2" 2>/dev/null ) >/dev/null 2>&1 & wd=$!; }
done_with() { kill "$wd" 2>/dev/null; }
# rename(2) made to fail, or to wait for a signal, by an LD_PRELOAD shim.
CCX=${CC:-cc}
SHIM=$T/renameshim.so
if $CCX -shared -fPIC -o "$SHIM" tests/tools/renameshim.c 2>"$T/err"; then
  # the sanitizer build's runtime must come first; the shim does not need it
  SHIMENV="LD_PRELOAD=$SHIM ASAN_OPTIONS=verify_asan_link_order=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
  mkdir "$T/g"
  expect fit_mask_rename_failure_leaves_no_texture 1 "m.fsm: Input/output error" "$T/g/t.png" \
    env $SHIMENV SHIM_RENAME_FAIL=m.fsm $FR fit "$T/face.fsg" -o "$T/g/m.fsm" --texture-out t.png
  [ ! -e "$T/g/m.fsm" ] && ok fit_mask_rename_failure_leaves_no_mask || no fit_mask_rename_failure_leaves_no_mask
  no_temp fit_mask_rename_failure_leaves_no_temporary "$T/g"
  $FR fit "$T/face.fsg" -o "$T/g/tex.fsm" --texture-out tex.png >/dev/null 2>&1
  expect export_obj_rename_failure_leaves_no_mtl 1 "x.obj: Input/output error" "$T/g/x.mtl" \
    env $SHIMENV SHIM_RENAME_FAIL=x.obj $FR export "$T/g/tex.fsm" -o "$T/g/x.obj"
  no_temp export_obj_rename_failure_leaves_no_temporary "$T/g"
  expect synth_landmarks_rename_failure_leaves_no_grid 1 "s.fsl: Input/output error" "$T/g/s.fsg" \
    env $SHIMENV SHIM_RENAME_FAIL=s.fsl $FR synth -o "$T/g/s.fsg" --landmarks "$T/g/s.fsl" --rows 8 --cols 8
  no_temp synth_rename_failure_leaves_no_temporary "$T/g"
  # A signal while the mask is being renamed, its texture already in place: neither stays.
  for sig in TERM INT HUP; do
    [ $sig = INT ] && [ -z "$DEF" ] && { skip "a_SIGINT_during_the_commit (env has no --default-signal)"; continue; }
    mkdir "$T/s$sig"
    env $SHIMENV SHIM_RENAME_HANG=m.fsm SHIM_READY="$T/s$sig.ready" $DEF \
      "$FRA" fit "$T/face.fsg" -o "$T/s$sig/m.fsm" --texture-out t.png >/dev/null 2>&1 &
    # (the fit reaches the rename in about a second; on a loaded machine, or under the
    # sanitizers, it took more than 30: wait up to 240 s, kill after 300)
    pid=$!; kill_in 300 $pid
    n=0; while [ ! -e "$T/s$sig.ready" ] && [ $n -lt 4800 ]; do sleep 0.05; n=$((n + 1)); done
    kill -$sig $pid; wait $pid 2>/dev/null; rc=$?; done_with
    if [ $rc -gt 128 ] && [ -z "$(ls -A "$T/s$sig")" ]; then ok "a_SIG${sig}_during_the_commit_leaves_nothing"
    else no "a_SIG${sig}_during_the_commit_leaves_nothing (exit $rc: $(ls -A "$T/s$sig" | tr '\n' ' '))"; fi
  done
else
  skip "rename_failures (no C compiler for the shim: $(head -n 1 "$T/err"))"
fi
# A signal in the middle of a large write (a 512 x 512 OBJ, about 60 MB): no temporary left.
for sig in INT TERM; do
  [ $sig = INT ] && [ -z "$DEF" ] && { skip "a_SIGINT_during_a_write (env has no --default-signal)"; continue; }
  mkdir "$T/w$sig"
  $DEF "$FRA" export "$T/face.fsm" --resolution 512 512 -o "$T/w$sig/big.obj" >/dev/null 2>&1 &
  pid=$!; kill_in 60 $pid
  n=0; while [ -z "$(ls -A "$T/w$sig")" ] && [ $n -lt 2000 ]; do n=$((n + 1)); done
  kill -$sig $pid; wait $pid 2>/dev/null; rc=$?; done_with
  left=$(ls -A "$T/w$sig")
  if [ $rc -gt 128 ] && [ -z "$left" ]; then ok "a_SIG${sig}_during_a_write_leaves_no_temporary"
  elif [ $rc -eq 0 ]; then skip "a_SIG${sig}_during_a_write (the write was done before the signal)"
  else no "a_SIG${sig}_during_a_write_leaves_no_temporary (exit $rc: $left)"; fi
done

# ---- escape sequences in input files and names -------------------------------------------
ESC=$(printf '\033')
printf 'v 0 0 0\n\033]0;PWNED\007\n' >"$T/e.obj"
$FR import "$T/e.obj" -o "$T/e.fsg" >"$T/out" 2>"$T/err"
if ! grep -q "$ESC" "$T/err" && grep -q 'statement .\\x1b\]0;PWNED\\x07' "$T/err"; then ok an_escape_in_a_file_is_escaped_in_the_message
else no an_escape_in_a_file_is_escaped_in_the_message; od -c "$T/err" | sed 's/^/  /' | head -n 6; fi
EN="$T/a${ESC}[2Jb.fsg"
$FR fit "$EN" -o "$T/e.fsm" >"$T/out" 2>"$T/err"
if ! grep -q "$ESC" "$T/err" && grep -q 'a\\x1b\[2Jb.fsg' "$T/err"; then ok an_escape_in_a_file_name_is_escaped
else no an_escape_in_a_file_name_is_escaped; od -c "$T/err" | sed 's/^/  /' | head -n 6; fi
printf 'facespline-au 1\nau 1 a\033]0;X\007b\ncp 0 0 1 0 0\n' >"$T/esc.fau"
$FR au --list --au-table "$T/esc.fau" >"$T/out" 2>"$T/err"
! grep -q "$ESC" "$T/out" && grep -q 'a\\x1b' "$T/out" && ok au_list_escapes_names_from_the_table || no au_list_escapes_names_from_the_table
# UTF-8 passes as it is.
U="$T/café.obj"
printf 'v 0 0 0\nbad\n' >"$U"
$FR import "$U" -o "$T/u.fsg" 2>"$T/err"
grep -q 'café.obj:2' "$T/err" && ok utf8_names_pass_unchanged || { no utf8_names_pass_unchanged; sed 's/^/  /' "$T/err"; }

# ---- where a fault is; hints that fit what was given --------------------------------------
# A binary PLY: 3 vertices, 2000 triangles, face 1234 names vertex 99999 (0x0001869f).
{
  printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty int x\nproperty int y\nproperty int z\n'
  printf 'element face 2000\nproperty list uchar int vertex_indices\nend_header\n'
  printf '\001\000\000\000\000\000\000\000\000\000\000\000'
  printf '\000\000\000\000\001\000\000\000\000\000\000\000'
  printf '\000\000\000\000\000\000\000\000\001\000\000\000'
  f=0; while [ $f -lt 2000 ]; do
    if [ $f -eq 1234 ]; then printf '\003\000\000\000\000\237\206\001\000\002\000\000\000'
    else printf '\003\000\000\000\000\001\000\000\000\002\000\000\000'; fi
    f=$((f + 1))
  done
} >"$T/deep.ply"
expect a_binary_ply_fault_names_the_face 1 "deep.ply: face: face 1234: vertex index 99999 is outside 0..2" "$T/d.fsg" \
  $FR import "$T/deep.ply" -o "$T/d.fsg"
grep -q 'deep.ply:[0-9]' "$T/err" && no a_binary_ply_fault_cites_no_line || ok a_binary_ply_fault_cites_no_line
# A mesh with no face on it: --region whole failing does not suggest --region whole.
# The hints are the tools' and follow the refusal, whichever detector refused: the sanitizer
# pass takes the geometric one (dlib searching a non-face's eight views costs 7 s of CPU a
# run there; its refusal of a non-face runs under the sanitizers in test_detect's blob and
# cli_landmarks' plane).
GB=""; [ -n "$FSP_SANITIZED" ] && GB="--detector geometric"
awk 'BEGIN { pi = 3.14159265; R = 20; C = 40
  for (i = 0; i <= R; i++) for (j = 0; j < C; j++) { t = pi * i / R; p = 2 * pi * j / C
    printf "v %g %g %g\n", 0.1 * sin(t) * cos(p), 0.15 * cos(t), 0.1 * sin(t) * sin(p) }
  for (i = 0; i < R; i++) for (j = 0; j < C; j++) { a = i * C + j + 1; b = i * C + (j + 1) % C + 1
    print "f", a, b, b + C; print "f", a, b + C, a + C } }' >"$T/ball.obj"
expect fit_region_whole_failing_suggests_a_box_or_landmarks 1 "give --region R0:R1,C0:C1 around the face, or --landmarks" "$T/b.fsm" \
  $FR fit "$T/ball.obj" --region whole $GB -o "$T/b.fsm"
grep -q 'give --region whole' "$T/err" && no fit_region_whole_failing_does_not_suggest_it_again || ok fit_region_whole_failing_does_not_suggest_it_again
$FR import "$T/ball.obj" --region whole -o "$T/ball.fsg" >/dev/null 2>&1
expect fit_of_a_grid_suggests_landmarks 1 "give --landmarks FILE.fsl with the points on the grid" "$T/b.fsm" \
  $FR fit "$T/ball.fsg" --param pinned $GB -o "$T/b.fsm"
expect import_auto_failing_suggests_the_region 1 "give --region whole or R0:R1,C0:C1" "$T/b.fsg" \
  $FR import "$T/ball.obj" $GB -o "$T/b.fsg"

# ---- a mask beyond a 32-bit float's range (pose) ------------------------------------------
# pose writes masks for export and render, which work in floats: a control point value or
# overlay offset above FLT_MAX (3.40282e+38) in magnitude is refused where the mask is read,
# naming the file, the line and the coordinate; nothing is written. 3e38 is within range.
big_cp() { # big_cp IN OUT ROW COL FIELD VALUE: cp ROW COL with its FIELD-th value (1 = x) set
  awk -v r="$3" -v c="$4" -v f="$5" -v v="$6" '$1 == "cp" && $2 == r && $3 == c { $(3 + f) = v } { print }' "$1" >"$2"
}
big_cp "$T/face.fsm" "$T/bigy.fsm" 5 7 2 1e39
line=$(grep -n '^cp 5 7 ' "$T/bigy.fsm" | cut -d: -f1)
expect pose_refuses_a_control_point_beyond_float_range 1 "bigy.fsm:$line: cp y: 1e+39 is more than 3.40282e+38 in magnitude" \
  "$T/bigy_posed.fsm" $FR pose "$T/bigy.fsm" --au 12=1 -o "$T/bigy_posed.fsm"
big_cp "$T/face.fsm" "$T/bigt.fsm" 0 15 5 -4e38
line=$(grep -n '^cp 0 15 ' "$T/bigt.fsm" | cut -d: -f1)
expect pose_refuses_a_texture_coordinate_beyond_float_range 1 "bigt.fsm:$line: cp t: -4e+38 is more than" \
  "$T/bigt_posed.fsm" $FR pose "$T/bigt.fsm" --au 12=1 -o "$T/bigt_posed.fsm"
big_cp "$T/face.fsm" "$T/in_range.fsm" 5 7 2 3e38
check pose_takes_a_control_point_within_float_range $FR pose "$T/in_range.fsm" --au 12=1 -o "$T/in_range_posed.fsm"
# A refined mask: its first overlay's first offset line, the normal offset set to 1e300.
if $FR fit "$T/face.fsg" -o "$T/ref.fsm" --landmarks "$T/face.fsl" --refine mouth >/dev/null 2>&1; then
  line=$(awk '$1 == "overlay" { getline; print NR; exit }' "$T/ref.fsm")
  awk -v l="$line" 'NR == l { $5 = 1e300 } { print }' "$T/ref.fsm" >"$T/bigo.fsm"
  expect pose_refuses_an_overlay_offset_beyond_float_range 1 "bigo.fsm:$line: overlay offset: 1e+300 is more than" \
    "$T/bigo_posed.fsm" $FR pose "$T/bigo.fsm" --au 12=1 -o "$T/bigo_posed.fsm"
  check pose_takes_the_refined_mask $FR pose "$T/ref.fsm" --au 12=1 -o "$T/ref_posed.fsm"
else
  no "pose_refuses_an_overlay_offset_beyond_float_range (fit --refine mouth failed)"
fi

# ---- one rule each: gzip padding, blanks in values, --texture-out -----------------------
# A gzip member padded with zeros reads as gzip -d reads it; other trailing bytes are an error.
awk 'BEGIN { print "v 0 0 0"; print "v 1 0 0"; print "v 0 1 0"; print "f 1 2 3" }' >"$T/tri.obj"
gzip -c "$T/tri.obj" >"$T/pad.obj.gz"; head -c 4096 /dev/zero >>"$T/pad.obj.gz"
if gzip -dc "$T/pad.obj.gz" >/dev/null 2>&1; then
  check import_reads_a_zero_padded_gzip $FR import "$T/pad.obj.gz" --axis 0 0 --rows 8 --cols 8 -o "$T/pad.fsg"
else
  skip "import_reads_a_zero_padded_gzip (this gzip -d refuses the padding too)"
fi
cp "$T/pad.obj.gz" "$T/junk.obj.gz"; printf 'junk' >>"$T/junk.obj.gz"
expect import_refuses_bytes_after_the_padding 1 "junk.obj.gz: byte [0-9]*, after the gzip data, is neither another gzip member nor zero padding" "$T/j.fsg" \
  $FR import "$T/junk.obj.gz" --axis 0 0 --rows 8 --cols 8 -o "$T/j.fsg"
gzip -c "$T/tri.obj" >"$T/two.obj.gz"; gzip -c "$T/tri.obj" >>"$T/two.obj.gz"
check import_reads_concatenated_members $FR import "$T/two.obj.gz" --axis 0 0 --rows 8 --cols 8 -o "$T/two.fsg"
# Option values are taken as written: a blank before a value is refused as one after it is.
for v in ' 0:10,0:10' '0:10,0:10 ' '0:10, 0:10' '0 :10,0:10'; do
  expect "region_with_a_blank_is_refused ('$v')" 2 "\\--region: '$v' is not" "$T/r.fsg" \
    $FR import "$T/tri.obj" --region "$v" -o "$T/r.fsg"
done
for v in ' 20' '20 '; do
  expect "rows_with_a_blank_is_refused ('$v')" 2 "\\--rows: '$v' is not" "$T/r.fsg" $FR synth -o "$T/r.fsg" --rows "$v"
  expect "smooth_with_a_blank_is_refused ('$v')" 2 "\\--smooth: '$v' is not" "$T/r.fsm" $FR fit "$T/face.fsg" -o "$T/r.fsm" --smooth "$v"
done
expect render_size_with_a_blank_is_refused 2 "\\--size: ' 16x16'" "$T/r.png" $FR render "$T/face.fsm" -o "$T/r.png" --size ' 16x16'
check au_lists_keep_their_blanks_around_commas $FR pose "$T/face.fsm" --au '12L=0.5, 26=0.2' -o "$T/r.fsm"
# --texture-out is named from the mask's folder and stays in it or below.
mkdir "$T/tx" "$T/tx/sub"
expect texture_out_may_not_leave_the_mask_folder 2 "\\--texture-out: '../x.png' leaves the mask's folder" "$T/x.png" \
  $FR fit "$T/face.fsg" -o "$T/tx/m.fsm" --texture-out ../x.png
expect texture_out_may_not_leave_it_by_a_detour 2 "leaves the mask's folder" "$T/x.png" \
  $FR fit "$T/face.fsg" -o "$T/tx/m.fsm" --texture-out sub/../../x.png
[ ! -e "$T/tx/m.fsm" ] && ok texture_out_refused_writes_no_mask || no texture_out_refused_writes_no_mask
check texture_out_into_a_subfolder $FR fit "$T/face.fsg" -o "$T/tx/m.fsm" --texture-out sub/t.png
[ -s "$T/tx/sub/t.png" ] && grep -q '^texture sub/t\.png$' "$T/tx/m.fsm" && ok texture_out_subfolder_is_recorded \
  || no texture_out_subfolder_is_recorded
exit 0
