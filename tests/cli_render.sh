#!/bin/sh
# tests/cli_render.sh — facerender render, animate and demo end to end: files and their
# headers, formats by extension, split runs byte-identical to one run, determinism, and bad
# input (clear error, exit 1 — or 2 for a usage error —, nothing left behind). Pictures are small (48..96 pixels).
. "$(dirname "$0")/cli_lib.sh"
expect_fail() { # expect_fail NAME PATTERN OUTPUT COMMAND...: exit 1, stderr pattern, no OUTPUT
  name=$1 pat=$2 outp=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  left=$(ls -A "$T/o" 2>/dev/null)
  if [ $rc -eq 1 ] && grep -q -- "$pat" "$T/err" && [ ! -e "$outp" ] && [ -z "$left" ]; then ok "$name"
  else no "$name (exit $rc, want 1; left: $left; stderr:)"; sed 's/^/  /' "$T/err"; fi
}
expect_usage() { # expect_usage NAME PATTERN OUTPUT COMMAND...: exit 2 (a usage error), stderr pattern, no OUTPUT
  name=$1 pat=$2 outp=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  left=$(ls -A "$T/o" 2>/dev/null)
  if [ $rc -eq 2 ] && grep -q -- "$pat" "$T/err" && [ ! -e "$outp" ] && [ -z "$left" ]; then ok "$name"
  else no "$name (exit $rc, want 2; left: $left; stderr:)"; sed 's/^/  /' "$T/err"; fi
}
u32() { # u32 FILE OFFSET: big-endian 32-bit number at OFFSET
  od -An -tu1 -j "$2" -N4 "$1" | awk '{ print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4 }'
}
byte() { od -An -tu1 -j "$2" -N1 "$1" | tr -d ' '; }

$FR synth -o "$T/face.fsg" --rows 60 --cols 60 --landmarks "$T/face.fsl" >/dev/null 2>&1
$FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/face.fsl" >/dev/null 2>&1
[ -s "$T/face.fsm" ] || { no "cli_render_setup (synth + fit failed)"; exit 1; }
mkdir "$T/o"

# ---- render -------------------------------------------------------------------------------
check render_writes_a_png $FR render "$T/face.fsm" -o "$T/a.png" --size 96x64 --background 336699ff
[ "$(od -An -c -j1 -N3 "$T/a.png" | tr -d ' ')" = PNG ] && ok render_png_has_the_magic || no render_png_has_the_magic
[ "$(u32 "$T/a.png" 16)" = 96 ] && [ "$(u32 "$T/a.png" 20)" = 64 ] && ok render_png_has_the_requested_size || no render_png_has_the_requested_size
[ "$(byte "$T/a.png" 24)" = 8 ] && [ "$(byte "$T/a.png" 25)" = 6 ] && ok render_png_is_8_bit_rgba || no render_png_is_8_bit_rgba
check render_depth_16 $FR render "$T/face.fsm" -o "$T/a16.png" --size 64x64 --depth 16
[ "$(byte "$T/a16.png" 24)" = 16 ] && ok render_depth_16_writes_16_bit_samples || no render_depth_16_writes_16_bit_samples
check render_again $FR render "$T/face.fsm" -o "$T/b.png" --size 96x64 --background 336699ff
cmp -s "$T/a.png" "$T/b.png" && ok render_is_deterministic || no render_is_deterministic
check render_exr $FR render "$T/face.fsm" -o "$T/a.exr" --size 64x48
[ "$(od -An -tx1 -N4 "$T/a.exr" | tr -d ' ')" = 762f3101 ] && ok render_exr_has_the_openexr_magic || no render_exr_has_the_openexr_magic
check render_views_net_holes $FR render "$T/face.fsm" -o "$T/v.png" --size 64x64 --view profile --net --no-holes --samples 1
check render_yaw_pitch_tess $FR render "$T/face.fsm" -o "$T/y.png" --size 64x64 --yaw 20 --pitch -10 --tess 20x25 --compression 9
check render_scan $FR render "$T/face.fsm" -o "$T/s.png" --size 64x64 --scan "$T/face.fsg"
cmp -s "$T/s.png" "$T/y.png" && no render_scan_draws_something_else || ok render_scan_draws_something_else
check render_texture $FR render "$T/face.fsm" -o "$T/t.png" --size 64x64 --texture "$T/a.png"
cmp -s "$T/t.png" "$T/b.png" && no render_texture_changes_the_picture || ok render_texture_changes_the_picture
check render_expr_neutral $FR render "$T/face.fsm" -o "$T/n.png" --size 64x64 --expr neutral
check render_expr_friendly $FR render "$T/face.fsm" -o "$T/f.png" --size 64x64 --expr friendly
cmp -s "$T/n.png" "$T/f.png" && no render_expr_changes_the_picture || ok render_expr_changes_the_picture
check render_au $FR render "$T/face.fsm" -o "$T/au.png" --size 64x64 --au 12=1,26=0.5
cmp -s "$T/n.png" "$T/au.png" && no render_au_changes_the_picture || ok render_au_changes_the_picture

# ---- bad input: exit 1, a clear message, no output and no temporary file ---------------------
expect_usage bad_view_is_rejected "unknown view 'side'" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --view side
expect_usage size_zero_is_rejected "size" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --size 0x64
expect_usage size_above_16384_is_rejected "size" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --size 16385x64
expect_fail missing_texture_is_rejected "nope.png" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --texture "$T/nope.png"
expect_fail unreadable_texture_is_rejected "not a PNG or JPEG image" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --texture "$T/face.fsl"
expect_usage unknown_format_is_rejected ".png or .exr" "$T/o/x.tif" $FR render "$T/face.fsm" -o "$T/o/x.tif"
expect_usage bad_background_is_rejected "RRGGBBAA" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --background 12345
expect_fail missing_mask_is_rejected "nomask.fsm" "$T/o/x.png" $FR render "$T/nomask.fsm" -o "$T/o/x.png"
expect_fail unknown_expression_is_rejected "unknown expression 'nosuch'" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --expr nosuch

# An output that is an input is refused before anything is drawn; the input stays as it was.
cp "$T/a.png" "$T/tex.png"; cp "$T/tex.png" "$T/tex0.png"
expect_usage render_refuses_to_overwrite_its_texture "is the input" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/tex.png" --texture "$T/tex.png"
cmp -s "$T/tex.png" "$T/tex0.png" && ok render_leaves_its_input_intact || no render_leaves_its_input_intact
ln -s tex.png "$T/texlink.png"
expect_usage render_refuses_its_input_through_a_link "is the input" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/texlink.png" --texture "$T/tex.png"
# A texture is read with a limit (64 MiB), checked before reading a regular file and while
# reading anything else, so /dev/zero fails fast instead of filling 1 GiB.
expect_fail texture_from_dev_zero_stops_at_the_limit "limit of 67108864 bytes" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --texture /dev/zero
# The mask's own texture, missing: an error that says how to go on (export does the same).
sed 's/^texture .*//' "$T/face.fsm" >"$T/tm.fsm"; echo "texture gone.png" >>"$T/tm.fsm"
expect_fail missing_mask_texture_is_an_error "gone.png: the mask's texture cannot be read; give --no-texture" "$T/o/x.png" $FR render "$T/tm.fsm" -o "$T/o/x.png" --size 16x16
check missing_mask_texture_with_no_texture_renders $FR render "$T/tm.fsm" -o "$T/nt.png" --size 16x16 --no-texture

LP_NUM_THREADS=1 $FR render "$T/face.fsm" -o "$T/one_thread.png" --size 96x64 --background 336699ff 2>"$T/err"
cmp -s "$T/a.png" "$T/one_thread.png" && ok render_does_not_depend_on_llvmpipe_threads || no render_does_not_depend_on_llvmpipe_threads

# ---- OSMesa is loaded at the first drawing (FSP_OSMESA_LIBRARY names another library) ------
# What draws fails naming the library, leaving nothing; what does not draw runs without it.
nogl=libfsp-no-such-osmesa.so.8
expect_fail render_without_osmesa_names_the_library "OSMesa: cannot load $nogl, which drawing needs" "$T/o/x.png" \
  env FSP_OSMESA_LIBRARY=$nogl $FR render "$T/face.fsm" -o "$T/o/x.png" --size 16x16
printf 'facespline-seq 1\nfps 10\nkey 0 neutral smooth\nkey 0.1 friendly\n' >"$T/nogl.fsq"
expect_fail animate_without_osmesa_names_the_library "OSMesa: cannot load $nogl" "$T/o/f_0.png" \
  env FSP_OSMESA_LIBRARY=$nogl $FR animate "$T/face.fsm" "$T/nogl.fsq" -o "$T/o/f_%d.png" --size 16x16 --frames 0:1 --quiet
expect_fail render_with_a_library_that_is_not_osmesa "libz.so.1 has no OSMesaCreateContextAttribs" "$T/o/x.png" \
  env FSP_OSMESA_LIBRARY=libz.so.1 $FR render "$T/face.fsm" -o "$T/o/x.png" --size 16x16
check fit_runs_without_osmesa env FSP_OSMESA_LIBRARY=$nogl $FR fit "$T/face.fsg" -o "$T/nogl.fsm" --landmarks "$T/face.fsl"
check export_runs_without_osmesa env FSP_OSMESA_LIBRARY=$nogl $FR export "$T/face.fsm" -o "$T/nogl.obj" --resolution 12 12
# (the link line has no -lOSMesa: a start does not load it)
if command -v ldd >/dev/null 2>&1; then
  ldd "$FR" | grep -q 'libOSMesa\|libLLVM' && no facerender_does_not_link_osmesa || ok facerender_does_not_link_osmesa
fi

# ---- animate ------------------------------------------------------------------------------
# Every frame differs: neutral to friendly over 20 frames.
printf 'facespline-seq 1\nfps 10\nkey 0 neutral smooth\nkey 1.9 friendly\n' >"$T/seq.fsq"
mkdir "$T/one" "$T/split"
check animate_one_run $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/one/f_%04d.png" --size 48x48 --frames 0:19 --quiet
check animate_first_half $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/split/f_%04d.png" --size 48x48 --frames 0:9 --quiet
check animate_second_half $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/split/f_%04d.png" --size 48x48 --frames 10:19 --quiet
[ "$(ls "$T/one" | wc -l)" -eq 20 ] && ok animate_writes_one_file_per_frame || no animate_writes_one_file_per_frame
same=1
for f in "$T"/one/*; do cmp -s "$f" "$T/split/$(basename "$f")" || same=0; done
[ "$(ls "$T/split" | wc -l)" -eq 20 ] && [ $same -eq 1 ] && ok animate_split_runs_are_byte_identical || no animate_split_runs_are_byte_identical
cmp -s "$T/one/f_0000.png" "$T/one/f_0019.png" && no animate_frames_follow_the_sequence || ok animate_frames_follow_the_sequence
[ -s "$T/err" ] && no animate_quiet_prints_nothing || ok animate_quiet_prints_nothing
# The progress bar: on stderr when it is a terminal (script(1) gives one), never otherwise.
if command -v script >/dev/null 2>&1; then
  mkdir "$T/pb"
  script -qec "$FR animate '$T/face.fsm' '$T/seq.fsq' -o '$T/pb/f_%d.png' --size 16x16 --frames 0:2" /dev/null >"$T/pb.txt" 2>&1
  grep -q 'animate \[#' "$T/pb.txt" && grep -q '3/3' "$T/pb.txt" && ok animate_shows_progress_on_a_terminal || no animate_shows_progress_on_a_terminal
  $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/pb/g_%d.png" --size 16x16 --frames 0:2 2>"$T/err"
  [ -s "$T/err" ] && no animate_shows_no_progress_in_a_pipe || ok animate_shows_no_progress_in_a_pipe
else
  echo "skip animate_shows_progress_on_a_terminal (no script(1))"
fi
mkdir "$T/ex"
check animate_exr $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/ex/f_%02d.png" --exr --size 32x32 --frames 3:4 --timing
[ -s "$T/ex/f_03.exr" ] && [ -s "$T/ex/f_04.exr" ] && [ "$(ls "$T/ex" | wc -l)" -eq 2 ] && ok animate_exr_renames_and_writes_the_range || no animate_exr_renames_and_writes_the_range
grep -q "^timing: 2 frames" "$T/err" && ok animate_timing_reports_stages || no animate_timing_reports_stages
check animate_overshooting_range_is_clamped $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/ex/g_%d.png" --size 32x32 --frames 18:25 --quiet
[ -s "$T/ex/g_19.png" ] && [ ! -e "$T/ex/g_20.png" ] && ok animate_stops_at_the_last_frame || no animate_stops_at_the_last_frame

printf 'facespline-seq 1\nfps 10\nkey 0 neutral\nkey 1 nosuchexpression\n' >"$T/bad.fsq"
expect_fail unknown_au_is_rejected "--au" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --au 77=1
expect_fail sequence_with_unknown_expression_is_rejected "nosuchexpression" "$T/o/f_0000.png" $FR animate "$T/face.fsm" "$T/bad.fsq" -o "$T/o/f_%04d.png" --size 32x32
expect_usage bad_pattern_is_rejected "%d" "$T/o/f.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f.png" --size 32x32
expect_usage bad_frames_are_rejected "frames" "$T/o/f_0.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f_%d.png" --frames 9:3
expect_usage frames_without_a_colon_are_rejected "A:B" "$T/o/f_0.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f_%d.png" --frames 7
expect_usage samples_zero_is_rejected "samples" "$T/o/x.png" $FR render "$T/face.fsm" -o "$T/o/x.png" --samples 0
expect_usage option_without_value_is_rejected "needs a value" "$T/o/x.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o
# A width that does not fit in an int must be refused, not overflow (UBSan catches the overflow).
expect_usage huge_pattern_width_is_rejected "width" "$T/o/f_0.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f_%099999999999d.png" --size 16x16 --frames 0:0
expect_usage pattern_width_above_the_limit_is_rejected "width 65" "$T/o/f_0.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f_%065d.png" --size 16x16 --frames 0:0
mkdir "$T/w"
check animate_pattern_width_64_is_accepted $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/w/f_%064d.png" --size 16x16 --frames 3:3 --quiet
[ -s "$T/w/f_$(printf '%064d' 3).png" ] && ok animate_pattern_width_pads_the_frame_number || no animate_pattern_width_pads_the_frame_number
expect_fail frames_past_the_end_are_rejected "frames" "$T/o/f_0.png" $FR animate "$T/face.fsm" "$T/seq.fsq" -o "$T/o/f_%d.png" --frames 40:50

# ---- demo: its folder checked before any work, as every command's outputs ------------------
: >"$T/afile"
expect_usage demo_folder_that_is_a_file_is_refused "afile" "$T/afile/face.fsg" $FR demo -o "$T/afile" --quiet
mkdir -p "$T/dd/face.fsm"
expect_usage demo_output_that_is_a_folder_is_refused "face.fsm" "$T/dd/face.fsg" $FR demo -o "$T/dd" --quiet

# ---- demo (skipped under the sanitizers: it renders some sixty 512 x 512 pictures) ----------
if [ -n "$FSP_SANITIZED" ]; then
  echo "skip demo_writes_the_figures (sanitizer pass)"
else
  # On a terminal (script(1) gives one) the demo draws a bar on stderr for the figures, the
  # animation and the ICT head; --quiet draws none and still writes everything.
  if command -v script >/dev/null 2>&1; then
    script -qec "$FR demo -o '$T/demo'; echo exit=\$?" /dev/null >"$T/out" 2>&1
    grep -q '^exit=0' "$T/out" && ok demo_runs || { no demo_runs; tr '\r' '\n' <"$T/out" | tail -n 5 | sed 's/^/  /'; }
  else
    check demo_runs $FR demo -o "$T/demo"
  fi
  for f in net.png scan_vs_mask.png expressions.png neutral.png friendly.png angry.png sad.png anim/frame_0000.png anim/frame_0050.png; do
    [ -s "$T/demo/$f" ] || no "demo_writes_$f"
  done
  [ "$(u32 "$T/demo/expressions.png" 16)" = 2048 ] && ok demo_expressions_has_four_panels || no demo_expressions_has_four_panels
  grep -q "pinned" "$T/out" && grep -q "expressions.png" "$T/out" && ok demo_prints_the_fit_report_and_the_files || no demo_prints_the_fit_report_and_the_files
  # the shipped ICT head plain and refined, a close-up of mouth and eyes side by side
  if [ -f data/ict/generic_neutral_mesh.obj.gz ]; then
    [ "$(u32 "$T/demo/ict_refine.png" 16)" = 1024 ] && [ "$(u32 "$T/demo/ict_refine.png" 20)" = 512 ] &&
      grep -q '^overlay mouth 2' "$T/demo/ict_refined.fsm" && ! grep -q '^overlay' "$T/demo/ict_head.fsm" &&
      ok demo_shows_the_ict_head_refined_beside_plain || no demo_shows_the_ict_head_refined_beside_plain
  else
    echo "skip demo_shows_the_ict_head_refined_beside_plain (no data/ict)"
  fi
  if command -v script >/dev/null 2>&1; then
    grep -q 'figures \[#' "$T/out" && grep -q 'animate \[#' "$T/out" && grep -q '51/51' "$T/out" &&
      { [ ! -f data/ict/generic_neutral_mesh.obj.gz ] || grep -q 'ict head \[#' "$T/out"; } &&
      ok demo_shows_progress_on_a_terminal || no demo_shows_progress_on_a_terminal
    script -qec "$FR demo -o '$T/demo_quiet' --quiet; echo exit=\$?" /dev/null >"$T/out" 2>&1
    if grep -q '^exit=0' "$T/out" && ! grep -q '\[[#.]' "$T/out" && [ -s "$T/demo_quiet/anim/frame_0050.png" ]; then
      ok demo_quiet_shows_no_progress_on_a_terminal
    else no demo_quiet_shows_no_progress_on_a_terminal; tr '\r' '\n' <"$T/out" | tail -n 5 | sed 's/^/  /'; fi
  else
    echo "skip demo_shows_progress_on_a_terminal (no script(1))"
  fi
fi
exit 0
