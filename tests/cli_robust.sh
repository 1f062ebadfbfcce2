#!/bin/sh
# tests/cli_robust.sh — absurd inputs against every command: no output that its reader would
# refuse (inf, nan), no command that replaces one of its own inputs, a moved mask that keeps
# its texture, and how outputs replace files (mode, symbolic links, write errors, size limits).
. "$(dirname "$0")/cli_lib.sh"
same() { # same NAME FILE COPY: FILE still has the bytes of COPY
  cmp -s "$2" "$3" && ok "$1" || no "$1"
}

$FR synth -o "$T/face.fsg" --rows 40 --cols 40 --landmarks "$T/face.fsl" >/dev/null 2>&1
$FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/face.fsl" >/dev/null 2>&1
[ -s "$T/face.fsm" ] || { no "cli_robust_setup (synth + fit failed)"; exit 1; }

# ---- 2. writers write only what their readers accept -----------------------------------------
# AU intensities are bounded (|w| <= 10, FSP_AU_MAX_INTENSITY); the error names the value.
expect export_refuses_an_intensity_above_the_bound 2 "intensity '1e308' is outside -10..10" "$T/d.gltf" \
  $FR export "$T/face.fsm" --au 12L=1e308 -o "$T/d.gltf"
expect export_morph_targets_refuse_a_huge_weight 2 "intensity '1e39' is outside -10..10" "$T/d.gltf" \
  $FR export "$T/face.fsm" --morph-targets --au 12L=1e39 -o "$T/d.gltf"
expect pose_refuses_an_intensity_above_the_bound 2 "intensity '1e308' is outside -10..10" "$T/p.fsm" \
  $FR pose "$T/face.fsm" --au 12L=1e308 -o "$T/p.fsm"
expect render_refuses_an_intensity_above_the_bound 1 "intensity '-11' is outside -10..10" "$T/p.png" \
  $FR render "$T/face.fsm" --au 12L=-11 -o "$T/p.png"
check pose_accepts_the_bound $FR pose "$T/face.fsm" --au 12L=10,26=-10 -o "$T/p10.fsm"
printf 'facespline-seq 1\nfps 10\nkey 0 neutral\nkey 1 au 12L=1e300\n' >"$T/huge.fsq"
mkdir "$T/fr"
expect sequence_refuses_an_intensity_above_the_bound 1 "huge.fsq:4" "$T/fr/f_0.png" \
  $FR animate "$T/face.fsm" "$T/huge.fsq" -o "$T/fr/f_%d.png" --size 16x16
# A mask whose control points are huge but finite: its posed, tessellated (float) mesh is not.
awk '/^cp / { $4 = $4 * 1e300; $5 = $5 * 1e300 } { print }' "$T/face.fsm" >"$T/huge.fsm"
for f in obj ply gltf glb; do
  expect "export_$f refuses_a_mesh_that_is_not_finite" 1 "not finite" "$T/h.$f" \
    $FR export "$T/huge.fsm" -o "$T/h.$f"
done
no_temp export_leaves_no_temporary "$T"
# Grids whose samples are at +-1e308 in one coordinate, x, y or z in turn: the fit
# overflows in that coordinate alone; no mask of nan, and the message names it.
for c in 1 2 3; do
  axis=$(echo xyz | cut -c $c)
  awk -v c=$c 'NR <= 3 && !/^[-0-9n]/ { print; next } /^[-0-9]/ { $c = ($c < 0 ? -1e308 : 1e308) } { print }' \
    "$T/face.fsg" >"$T/huge.fsg"
  expect "fit_refuses_a_result_that_is_not_finite_in_$axis" 1 "control point [0-9]* [0-9]*: $axis = " "$T/h.fsm" \
    $FR fit "$T/huge.fsg" -o "$T/h.fsm"
done
# Samples at 1e160 fit, but the squares of the errors overflow: refused, nothing printed.
awk 'NR <= 3 && !/^[-0-9n]/ { print; next } /^[-0-9]/ { $1 *= 1e160; $2 *= 1e160; $3 *= 1e160 } { print }' \
  "$T/face.fsg" >"$T/huge.fsg"
expect fit_refuses_errors_that_are_not_finite 1 "errors are not finite" "$T/h.fsm" $FR fit "$T/huge.fsg" -o "$T/h.fsm"
[ -s "$T/out" ] && no "fit_prints_nothing_when_it_refuses ($(head -n 1 "$T/out"))" || ok fit_prints_nothing_when_it_refuses
# At 1e100 the fit succeeds and prints its report: finite numbers, no nan or inf.
awk 'NR <= 3 && !/^[-0-9n]/ { print; next } /^[-0-9]/ { $1 *= 1e100; $2 *= 1e100; $3 *= 1e100 } { print }' \
  "$T/face.fsg" >"$T/e100.fsg"
if $FR fit "$T/e100.fsg" -o "$T/e100.fsm" >"$T/out" 2>"$T/err" && grep -q '^rms_closest  *[0-9]' "$T/out" &&
   ! grep -qi 'nan\|inf' "$T/out" "$T/e100.fsm"; then ok fit_prints_no_nan
else no fit_prints_no_nan; sed 's/^/  /' "$T/out" "$T/err"; fi
expect synth_refuses_noise_that_overflows 1 "not finite" "$T/n.fsg" $FR synth -o "$T/n.fsg" --noise 1e308
printf 'v 1e308 0 0\nv -1e308 1e308 0\nv 0 -1e308 1e308\nv 1e308 1e308 -1e308\nf 1 2 3\nf 1 3 4\nf 2 3 4\n' >"$T/huge.obj"
"$FR" import "$T/huge.obj" -o "$T/hi.fsg" >"$T/out" 2>"$T/err"; rc=$?
if [ $rc -eq 0 ]; then
  grep -v '^nan$' "$T/hi.fsg" | grep -q 'inf\|nan' && no import_writes_only_finite_samples || ok import_writes_only_finite_samples
else
  [ $rc -eq 1 ] && grep -q "not finite\|beyond the scanner's range" "$T/err" && [ ! -e "$T/hi.fsg" ] &&
    ok import_writes_only_finite_samples \
    || { no "import_writes_only_finite_samples (exit $rc)"; sed 's/^/  /' "$T/err"; }
fi

# ---- 3. no command destroys its own input --------------------------------------------------
# Two new outputs named without a folder are two files (the first command of docs/fitting.md): the
# same-file check once compared garbled names and refused them.
case $FR in /*) FRA=$FR ;; *) FRA=$PWD/$FR ;; esac
mkdir "$T/cwd"
if (cd "$T/cwd" && "$FRA" synth -o a.fsg --landmarks a.fsl --rows 20 --cols 20) >"$T/out" 2>"$T/err" &&
   [ -s "$T/cwd/a.fsg" ] && [ -s "$T/cwd/a.fsl" ]; then ok bare_output_names_are_two_files
else no bare_output_names_are_two_files; sed 's/^/  /' "$T/err"; fi
(cd "$T/cwd" && "$FRA" synth -o b.fsg --landmarks ./b.fsg --rows 20 --cols 20) >"$T/out" 2>"$T/err"
[ $? -eq 2 ] && grep -q "same file" "$T/err" && ok bare_output_names_same_file_refused \
  || { no bare_output_names_same_file_refused; sed 's/^/  /' "$T/err"; }
cp "$T/face.fsg" "$T/a.fsg"; cp "$T/face.fsl" "$T/a.fsl"; cp "$T/face.fsm" "$T/a.fsm"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$T/m.obj"; cp "$T/m.obj" "$T/m0.obj"
expect import_refuses_its_input_as_output 2 "is the input" "$T/none" $FR import "$T/m.obj" -o "$T/m.obj"
same import_leaves_its_input_intact "$T/m.obj" "$T/m0.obj"
expect fit_refuses_its_scan_as_output 2 "is the input" "$T/none" $FR fit "$T/a.fsg" -o "$T/a.fsg"
same fit_leaves_its_scan_intact "$T/a.fsg" "$T/face.fsg"
expect fit_refuses_its_landmarks_as_output 2 "is the input" "$T/none" $FR fit "$T/a.fsg" --landmarks "$T/a.fsl" -o "$T/a.fsl"
same fit_leaves_its_landmarks_intact "$T/a.fsl" "$T/face.fsl"
expect fit_refuses_a_spelling_of_its_input 2 "is the input" "$T/none" $FR fit "$T/a.fsg" -o "$T/./a.fsg"
ln "$T/a.fsg" "$T/hard.fsg"
expect fit_refuses_a_hard_link_to_its_input 2 "is the input" "$T/none" $FR fit "$T/a.fsg" -o "$T/hard.fsg"
ln -s a.fsg "$T/soft.fsg"
expect fit_refuses_a_symlink_to_its_input 2 "is the input" "$T/none" $FR fit "$T/a.fsg" -o "$T/soft.fsg"
same fit_leaves_its_linked_scan_intact "$T/a.fsg" "$T/face.fsg"
expect synth_refuses_one_file_for_both_outputs 2 "same file" "$T/b.fsg" $FR synth -o "$T/b.fsg" --landmarks "$T/b.fsg"
expect synth_refuses_two_spellings_of_one_output 2 "same file" "$T/b.fsg" $FR synth -o "$T/b.fsg" --landmarks "$T/./b.fsg"
expect pose_refuses_its_input_as_output 2 "is the input" "$T/none" $FR pose "$T/a.fsm" --expr happiness -o "$T/a.fsm"
same pose_leaves_its_input_intact "$T/a.fsm" "$T/face.fsm"
cp data/share/default.fau "$T/t.fau"
expect pose_refuses_its_au_table_as_output 2 "is the input" "$T/none" $FR pose "$T/a.fsm" --expr happiness --au-table "$T/t.fau" -o "$T/t.fau"
same pose_leaves_its_au_table_intact "$T/t.fau" data/share/default.fau
ln -s a.fsm "$T/mask_link.gltf"
expect export_refuses_its_input_as_output 2 "is the input" "$T/none" $FR export "$T/a.fsm" -o "$T/mask_link.gltf"
same export_leaves_its_input_intact "$T/a.fsm" "$T/face.fsm"
# A non-regular output is never replaced by a file.
mkdir "$T/dir.fsg"
expect fit_refuses_to_replace_a_directory 2 "not a regular file" "$T/none" $FR fit "$T/a.fsg" -o "$T/dir.fsg"
[ -d "$T/dir.fsg" ] && ok fit_leaves_the_directory || no fit_leaves_the_directory

# ---- 4. a mask moved or written elsewhere keeps its texture ----------------------------------
mkdir "$T/src" "$T/other" "$T/other/deep"
$FR fit "$T/face.fsg" -o "$T/src/t.fsm" --texture-out t.png >/dev/null 2>&1
check pose_into_another_folder $FR pose "$T/src/t.fsm" --expr happiness -o "$T/other/h.fsm"
grep -q '^texture \.\./src/t\.png$' "$T/other/h.fsm" && ok pose_rewrites_the_texture_for_the_new_folder \
  || { no pose_rewrites_the_texture_for_the_new_folder; grep '^texture' "$T/other/h.fsm" | sed 's/^/  /'; }
check render_of_the_moved_mask_finds_its_texture $FR render "$T/other/h.fsm" -o "$T/other/h.png" --size 16x16
check pose_from_the_moved_mask_again $FR pose "$T/other/h.fsm" --expr neutral -o "$T/other/deep/n.fsm"
grep -q '^texture \.\./\.\./src/t\.png$' "$T/other/deep/n.fsm" && ok pose_rewrites_the_texture_twice || no pose_rewrites_the_texture_twice
check pose_back_into_the_same_folder $FR pose "$T/other/deep/n.fsm" --expr neutral -o "$T/src/n.fsm"
grep -q '^texture t\.png$' "$T/src/n.fsm" && ok pose_back_gives_the_plain_name || no pose_back_gives_the_plain_name
FRA=$(cd "$(dirname "$FR")" && pwd)/$(basename "$FR")
(cd "$T/src" && "$FRA" pose t.fsm --expr neutral -o ../other/c.fsm) >/dev/null 2>&1
grep -q '^texture \.\./src/t\.png$' "$T/other/c.fsm" && ok pose_with_relative_paths_rewrites_the_texture || no pose_with_relative_paths_rewrites_the_texture
# fit --texture names the image from the current folder, as every other file argument
# does; the mask records it from its own folder, where render and export look for it.
mkdir "$T/fx" "$T/fx/sub"
cp "$T/src/t.png" "$T/fx/tex.png"
(cd "$T/fx" && "$FRA" fit ../face.fsg -o sub/m.fsm --texture tex.png) >/dev/null 2>&1
grep -q '^texture \.\./tex\.png$' "$T/fx/sub/m.fsm" && ok fit_records_the_texture_from_the_mask_folder \
  || { no fit_records_the_texture_from_the_mask_folder; grep '^texture' "$T/fx/sub/m.fsm" | sed 's/^/  /'; }
(cd "$T/fx" && "$FRA" render sub/m.fsm -o r.png --size 16x16) >/dev/null 2>"$T/err" && [ -s "$T/fx/r.png" ] &&
  ok render_finds_the_texture_fit_recorded || { no render_finds_the_texture_fit_recorded; sed 's/^/  /' "$T/err"; }
(cd "$T/fx/sub" && "$FRA" fit ../../face.fsg -o ../m.fsm --texture ../sub/../tex.png) >/dev/null 2>&1
grep -q '^texture tex\.png$' "$T/fx/m.fsm" && ok fit_texture_beside_the_mask_is_its_plain_name || no fit_texture_beside_the_mask_is_its_plain_name
(cd "$T/fx" && "$FRA" fit ../face.fsg -o sub/a.fsm --texture "$T/fx/tex.png") >/dev/null 2>&1
grep -q "^texture $T/fx/tex\.png\$" "$T/fx/sub/a.fsm" && ok fit_keeps_an_absolute_texture || no fit_keeps_an_absolute_texture
(cd "$T/fx" && "$FRA" fit ../face.fsg -o sub/n.fsm --texture nodir/tex.png) >/dev/null 2>"$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'nodir/tex.png cannot be located' "$T/err" && [ ! -e "$T/fx/sub/n.fsm" ] &&
  ok fit_refuses_a_texture_in_no_folder || { no "fit_refuses_a_texture_in_no_folder (exit $rc)"; sed 's/^/  /' "$T/err"; }
# A missing texture: render and export both refuse, both name --no-texture.
sed 's/^texture .*/texture gone.png/' "$T/src/t.fsm" >"$T/src/gone.fsm"
expect render_refuses_a_missing_mask_texture 1 "gone.png.*--no-texture" "$T/g.png" $FR render "$T/src/gone.fsm" -o "$T/g.png"
expect export_refuses_a_missing_mask_texture 1 "gone.png.*--no-texture" "$T/g.gltf" $FR export "$T/src/gone.fsm" -o "$T/g.gltf"
check export_no_texture_goes_without $FR export "$T/src/gone.fsm" -o "$T/g.gltf" --no-texture
grep -q 'gone.png' "$T/g.gltf" && no export_no_texture_names_no_image || ok export_no_texture_names_no_image

# ---- 5. how outputs replace files -------------------------------------------------------------
$FR synth -o "$T/mode.fsg" --rows 8 --cols 8 >/dev/null 2>&1
chmod 640 "$T/mode.fsg"
$FR synth -o "$T/mode.fsg" --rows 9 --cols 9 >/dev/null 2>&1
[ "$(stat -c %a "$T/mode.fsg")" = 640 ] && ok overwriting_keeps_the_mode || no "overwriting_keeps_the_mode ($(stat -c %a "$T/mode.fsg"))"
mkdir "$T/real"
$FR synth -o "$T/real/r.fsg" --rows 8 --cols 8 >/dev/null 2>&1
ln -s real/r.fsg "$T/link.fsg"
check synth_through_a_symlink $FR synth -o "$T/link.fsg" --rows 9 --cols 9
[ -L "$T/link.fsg" ] && grep -q '^size 9 9$' "$T/real/r.fsg" && ok overwriting_writes_through_the_link || no overwriting_writes_through_the_link
no_temp symlink_write_leaves_no_temporary "$T/real"
ln -s nowhere/x.fsg "$T/dangling.fsg"
expect a_dangling_link_into_a_missing_folder_fails 2 "dangling.fsg" "$T/nowhere" $FR synth -o "$T/dangling.fsg" --rows 8 --cols 8
# A write that fails carries the system's reason (a file size limit gives EFBIG).
( trap '' XFSZ; ulimit -f 8; exec "$FR" synth -o "$T/big.fsg" --rows 200 --cols 200 ) >"$T/out" 2>"$T/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'File too large' "$T/err" && [ ! -e "$T/big.fsg" ] && ok a_failed_write_names_the_system_error \
  || { no "a_failed_write_names_the_system_error (exit $rc)"; sed 's/^/  /' "$T/err"; }
no_temp a_failed_write_leaves_no_temporary "$T"
# Inputs: a regular file above the limit is refused before it is read (a sparse file;
# a mesh's limit is 256 MiB of text).
truncate -s 268435457 "$T/huge_sparse.obj"
expect a_file_above_the_limit_is_refused_by_its_size 1 "268435457 bytes, larger than the limit of 268435456 bytes" "$T/x.fsg" \
  $FR import "$T/huge_sparse.obj" -o "$T/x.fsg"
rm -f "$T/huge_sparse.obj"
expect a_directory_is_no_input 1 "is a directory" "$T/x.fsm" $FR fit "$T/real" -o "$T/x.fsm"
# fit --texture-out: when the mask cannot be written, its texture is not left behind either.
mkdir "$T/tx" "$T/tx/m.fsm"
expect fit_texture_out_writes_nothing_when_the_mask_fails 2 "m.fsm" "$T/tx/t.png" \
  $FR fit "$T/face.fsg" -o "$T/tx/m.fsm" --texture-out t.png
no_temp fit_texture_out_leaves_no_temporary "$T/tx"
exit 0
