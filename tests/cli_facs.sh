#!/bin/sh
# tests/cli_facs.sh — facerender pose, au, export on a mask fitted by `facerender fit`:
# outputs, the default table, exports re-read independently (awk for OBJ, the PLY header,
# tests/tools/gltf_check.js for glTF where node is present), exit codes and messages.
. "$(dirname "$0")/cli_lib.sh"

$FR synth -o "$T/face.fsg" --rows 90 --cols 90 --landmarks "$T/face.fsl" >/dev/null 2>&1
check fit_for_the_facs_tests $FR fit "$T/face.fsg" -o "$T/face.fsm" --landmarks "$T/face.fsl"

# au
check au_print_default $FR au --print-default
cmp -s "$T/out" data/share/default.fau && ok au_print_default_is_the_installed_table || no au_print_default_is_the_installed_table
check au_list $FR au --list
for id in 1 2L 2R 4L 4R 5L 6L 7L 9L 10L 12L 12R 15L 17 20L 23 25 26 45L 45R; do
  grep -q "^$id " "$T/out" || { no "au_list_has_$id"; continue; }
done
ok au_list_has_the_required_aus
for e in neutral friendly angry sad happiness sadness anger surprise fear disgust; do
  grep -q "^$e " "$T/out" || no "au_list_has_expression_$e"
done
ok au_list_has_the_expressions
grep -q '^12L .*mouthSmileLeft' "$T/out" && ok au_list_shows_arkit_names || no au_list_shows_arkit_names
$FR au --print-default >"$T/copy.fau"
check au_list_reads_a_table_file $FR au --list --au-table "$T/copy.fau"

# pose
check pose_with_an_expression $FR pose "$T/face.fsm" --expr happiness -o "$T/happy.fsm"
[ "$(grep -c '^cp ' "$T/happy.fsm")" = 208 ] && ok posed_mask_has_208_control_points || no posed_mask_has_208_control_points
cmp -s "$T/face.fsm" "$T/happy.fsm" && no pose_changes_the_mask || ok pose_changes_the_mask
check pose_with_au_zero $FR pose "$T/face.fsm" --au 12=0,1=0 -o "$T/zero.fsm"
cmp -s "$T/face.fsm" "$T/zero.fsm" && ok intensity_zero_writes_the_neutral_mask || no intensity_zero_writes_the_neutral_mask
# control points above the nose row (rows 0..6) are not moved by AU12
check pose_with_au12 $FR pose "$T/face.fsm" --au 12=1 -o "$T/smile.fsm"
a=$(awk '$1 == "cp" && $2 < 7' "$T/face.fsm" | sort) b=$(awk '$1 == "cp" && $2 < 7' "$T/smile.fsm" | sort)
[ "$a" = "$b" ] && ok au12_leaves_rows_above_the_nose || no au12_leaves_rows_above_the_nose
a=$(awk '$1 == "cp" && $2 >= 7' "$T/face.fsm" | sort) b=$(awk '$1 == "cp" && $2 >= 7' "$T/smile.fsm" | sort)
[ "$a" != "$b" ] && ok au12_moves_the_mouth || no au12_moves_the_mouth

expect_exit pose_without_aus_is_usage 2 "needs" $FR pose "$T/face.fsm" -o "$T/x.fsm"
expect_exit pose_unknown_expression 2 "not an expression" $FR pose "$T/face.fsm" --expr grumpy -o "$T/x.fsm"
expect_exit pose_unknown_au 2 "column 6: AU 99 is not in the table" $FR pose "$T/face.fsm" --au 12=1,99=1 -o "$T/x.fsm"
expect_exit pose_bad_intensity 2 "not a number" $FR pose "$T/face.fsm" --au 12=abc -o "$T/x.fsm"
printf 'facespline-au 1\nau 12L s\ncp 8 20 0 0 0\n' >"$T/bad.fau"
expect_exit bad_table_names_file_line_and_field 1 "bad.fau:3: cp col" $FR pose "$T/face.fsm" --au 12L=1 --au-table "$T/bad.fau" -o "$T/x.fsm"
[ ! -e "$T/x.fsm" ] && ok failed_pose_leaves_no_output || no failed_pose_leaves_no_output

# export: counts and bounds of the OBJ (read by awk) are the tessellation's; PLY and glTF agree
check export_obj $FR export "$T/face.fsm" -o "$T/face.obj" --resolution 31 41
nv=$(grep -c '^v ' "$T/face.obj") nvt=$(grep -c '^vt ' "$T/face.obj") nvn=$(grep -c '^vn ' "$T/face.obj") nf=$(grep -c '^f ' "$T/face.obj")
# the 31 x 41 grid's vertices and those where its edges cross the trim curves
[ "$nv" -gt 1271 ] && [ "$nv" -lt 1500 ] && [ "$nvt" = "$nv" ] && [ "$nvn" = "$nv" ] && ok obj_has_31x41_vertices_and_the_cuts || no "obj_has_31x41_vertices_and_the_cuts ($nv $nvt $nvn)"
[ "$nf" -gt 2000 ] && [ "$nf" -lt 2600 ] && ok obj_has_the_triangles_outside_the_holes || no "obj_has_the_triangles_outside_the_holes ($nf)"
awk -v n="$nv" '$1 == "f" { for (i = 2; i <= 4; i++) { split($i, a, "/"); if (a[1] < 1 || a[1] > n) bad = 1 } } END { exit bad }' "$T/face.obj" \
  && ok obj_faces_index_its_vertices || no obj_faces_index_its_vertices
check export_no_trims $FR export "$T/face.fsm" -o "$T/whole.obj" --resolution 31 41 --no-trims
[ "$(grep -c '^v ' "$T/whole.obj")" = 1271 ] && [ "$(grep -c '^f ' "$T/whole.obj")" = 2400 ] \
  && ok no_trims_exports_the_whole_grid || no no_trims_exports_the_whole_grid
bounds() { awk '$1 == "v" { for (k = 1; k <= 3; k++) { x = $(k + 1) + 0; if (n == 0 || x < lo[k]) lo[k] = x; if (n == 0 || x > hi[k]) hi[k] = x } n++ }
  END { printf "%.5g %.5g %.5g %.5g %.5g %.5g\n", lo[1], lo[2], lo[3], hi[1], hi[2], hi[3] }' "$1"; }
objb=$(bounds "$T/face.obj")
# the extension whatever its case: the same OBJ
check export_upper_case_obj $FR export "$T/face.fsm" -o "$T/FACE.OBJ" --resolution 31 41
cmp -s "$T/face.obj" "$T/FACE.OBJ" && ok upper_case_obj_is_the_obj || no upper_case_obj_is_the_obj
check export_ply $FR export "$T/face.fsm" -o "$T/face.ply" --resolution 31 41
grep -a -q "^element vertex $nv\$" "$T/face.ply" && grep -a -q "^element face $nf\$" "$T/face.ply" \
  && ok ply_counts_match_the_obj || no ply_counts_match_the_obj
check export_posed_obj $FR export "$T/face.fsm" -o "$T/smile.obj" --resolution 31 41 --au 12=1
[ "$(bounds "$T/smile.obj")" != "$objb" ] && ok posed_export_differs || no posed_export_differs
expect_exit export_bad_extension 2 "must end in" $FR export "$T/face.fsm" -o "$T/face.stl"
expect_exit morph_targets_need_gltf 2 "needs a .gltf or .glb" $FR export "$T/face.fsm" -o "$T/m.obj" --morph-targets
expect_exit bad_resolution 2 "resolution" $FR export "$T/face.fsm" -o "$T/m.obj" --resolution 1 5000

check export_glb_with_morph_targets $FR export "$T/face.fsm" -o "$T/face.glb" --resolution 31 41 --morph-targets
check export_gltf_arkit $FR export "$T/face.fsm" -o "$T/face.gltf" --resolution 31 41 --morph-targets --names arkit --expr surprise
if command -v node >/dev/null 2>&1; then
  for f in face.glb face.gltf; do
    if node tests/tools/gltf_check.js "$T/$f" >"$T/rd" 2>"$T/err"; then
      set -- $(cat "$T/rd")
      [ "$2" = "$nv" ] && [ "$4" = "$nf" ] && ok "${f}_reread_has_the_obj_counts" || no "${f}_reread_has_the_obj_counts ($2 $4)"
      [ "$6" = 27 ] && ok "${f}_has_one_target_per_au" || no "${f}_has_one_target_per_au ($6)"
      gb=$(awk -v a="$8" -v b="$9" -v c="${10}" -v d="${12}" -v e="${13}" -v f="${14}" 'BEGIN { printf "%.5g %.5g %.5g %.5g %.5g %.5g\n", a, b, c, d, e, f }')
      [ "$gb" = "$objb" ] && ok "${f}_bounds_are_the_obj_bounds" || no "${f}_bounds_are_the_obj_bounds ($gb vs $objb)"
    else
      no "${f}_reread"; sed 's/^/  /' "$T/err"
    fi
  done
  grep -q 'mouthSmileLeft' "$T/rd" && grep -q 'browInnerUp' "$T/rd" && grep -q 'jawOpen' "$T/rd" \
    && ok gltf_arkit_target_names || no gltf_arkit_target_names
else
  echo "skip gltf_reread (node is not installed)"
fi

# the texture is referenced relative to the output
/usr/bin/printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\000\000\002\000\000\000\002\010\002\000\000\000\375\324\232\163\000\000\000\026\111\104\101\124\170\234\143\370\337\340\160\140\101\002\203\202\103\102\303\202\003\000\054\341\006\040\226\175\101\145\000\000\000\000\111\105\116\104\256\102\140\202' >"$T/skin.png"
mkdir -p "$T/o"
grep -v '^texture ' "$T/face.fsm" >"$T/tex.fsm"; echo 'texture skin.png' >>"$T/tex.fsm"
check export_textured_obj $FR export "$T/tex.fsm" -o "$T/o/t.obj" --resolution 11 11
grep -q '^mtllib t.mtl$' "$T/o/t.obj" && grep -q '^map_Kd ../skin.png$' "$T/o/t.mtl" \
  && ok obj_references_the_texture || no obj_references_the_texture
check export_textured_gltf $FR export "$T/tex.fsm" -o "$T/o/t.gltf" --resolution 11 11
grep -q '"images":\[{"uri":"../skin.png"}\]' "$T/o/t.gltf" && ok gltf_references_the_texture || no gltf_references_the_texture
check export_textured_glb $FR export "$T/tex.fsm" -o "$T/o/t.glb" --resolution 11 11
grep -a -q '"mimeType":"image/png"' "$T/o/t.glb" && ok glb_embeds_the_texture || no glb_embeds_the_texture
ls -A "$T/o" | grep -q '^\.' && no export_leaves_no_temporary || ok export_leaves_no_temporary

# a frame of a sequence poses like its intensities
printf 'facespline-seq 1\nfps 10\nkey 0 neutral\nkey 1 au 12=1 smooth\nkey 2 happiness hold\n' >"$T/s.fsq"
check pose_with_a_sequence_frame $FR pose "$T/face.fsm" --seq "$T/s.fsq" --frame 10 -o "$T/seq10.fsm"
cmp -s "$T/seq10.fsm" "$T/smile.fsm" && ok sequence_key_frame_is_the_key_pose || no sequence_key_frame_is_the_key_pose
check pose_with_the_sequence_midpoint $FR pose "$T/face.fsm" --seq "$T/s.fsq" --frame 5 --au 12=-0.5 -o "$T/seq5.fsm"
cmp -s "$T/seq5.fsm" "$T/face.fsm" && ok smooth_midpoint_is_half_the_key || no smooth_midpoint_is_half_the_key
printf 'facespline-seq 1\nfps 10\nkey 1 neutral\nkey 0.5 happiness\n' >"$T/bad.fsq"
expect_exit bad_sequence_names_file_line_and_field 1 "bad.fsq:4: key time" $FR pose "$T/face.fsm" --seq "$T/bad.fsq" -o "$T/x.fsm"
