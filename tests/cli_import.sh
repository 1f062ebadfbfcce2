#!/bin/sh
# tests/cli_import.sh — facerender import on the shipped Fran scan and on bad meshes.
. "$(dirname "$0")/cli_lib.sh"
expect_exit() { expect_exit_out "$@"; } # NAME CODE PATTERN COMMAND...: the pattern in stderr or stdout

expect_exit fran_imports 0 "2205 valid samples, with colour" \
  $FR import data/fran/fran_cut.vtk --axis 0 0 --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg"
head -n 2 "$T/fran.fsg" | grep -q '^size 49 45$' && ok fran_grid_has_the_scan_layout || no fran_grid_has_the_scan_layout
# Colours come from the texture: the grid's samples have six values.
[ "$(sed -n '5p' "$T/fran.fsg" | wc -w)" = 6 ] && ok fran_samples_have_colour || no fran_samples_have_colour
expect_exit fran_fits_registered 0 '"param": "registered"' \
  $FR fit "$T/fran.fsg" -o "$T/fran.fsm" --landmarks data/fran/fran.fsl --json
rms=$(sed -n 's/.*"rms_closest": \([-0-9.e+]*\).*/\1/p' "$T/out" | head -n 1)
awk -v r="$rms" 'BEGIN { exit !(r > 0 && r < 0.005) }' && ok fran_fit_is_within_5mm || no "fran_fit_is_within_5mm ($rms)"

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' >"$T/bad.obj"
expect_exit bad_obj_names_line_and_field 1 "bad.obj:4: face" $FR import "$T/bad.obj" -o "$T/x.fsg"
[ ! -e "$T/x.fsg" ] && ok failed_import_leaves_no_output || no failed_import_leaves_no_output
printf '# vtk DataFile Version 3.0\nt\nBINARY\n' >"$T/bin.vtk"
expect_exit binary_vtk_is_unsupported 1 "bin.vtk:3: format" $FR import "$T/bin.vtk" -o "$T/x.fsg"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$T/plain.obj"
expect_exit texture_needs_texcoords 1 "no texture coordinates" $FR import "$T/plain.obj" --texture data/fran/fran_cut.png -o "$T/x.fsg"
cp "$T/plain.obj" "$T/plain.stl"
expect_exit unknown_extension 1 "unknown mesh format" $FR import "$T/plain.stl" -o "$T/x.fsg"
expect_exit unreadable_texture 1 "nothere.png" $FR import data/fran/fran_cut.vtk --texture "$T/nothere.png" -o "$T/x.fsg"
expect_exit bad_rows_is_usage 2 "--rows" $FR import data/fran/fran_cut.vtk --rows 1 -o "$T/x.fsg"

# Extensions are read whatever their case, gzipped or not.
cp data/fran/fran_cut.vtk "$T/FRAN.VTK"
expect_exit upper_case_vtk_imports 0 "2205 valid samples" $FR import "$T/FRAN.VTK" --axis 0 0 --rows 49 --cols 45 -o "$T/upper.fsg"
cp "$T/plain.obj" "$T/plain.OBJ"
gzip -9 -c "$T/plain.obj" >"$T/plain.Obj.GZ"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >"$T/plain.PLY"
for m in plain.OBJ plain.Obj.GZ plain.PLY; do
  expect_exit "mixed_case_${m#plain.}_imports" 0 "3 vertices, 1 triangles" $FR import "$T/$m" --axis 0 0 --rows 4 --cols 4 -o "$T/m.fsg"
done

# The head scanner: region options, bad values, gzip input.
expect_exit region_and_axis_conflict 2 "give one of them" $FR import data/fran/fran_cut.vtk --axis 0 0 --region whole -o "$T/x.fsg"
for bad in nope 5:3,0:10 0:512,0:10 0:10,0:512 -1:10,0:10 0:10,3:3 0:10,0:20x 0:10 ""; do
  expect_exit "bad_region_${bad:-empty}_is_usage" 2 "--region" $FR import data/fran/fran_cut.vtk --region "$bad" -o "$T/x.fsg"
done
expect_exit region_without_value_is_usage 2 "--region" $FR import data/fran/fran_cut.vtk -o "$T/x.fsg" --region
expect_exit bad_cols_is_usage 2 "--cols" $FR import data/fran/fran_cut.vtk --cols 513 -o "$T/x.fsg"
expect_exit bad_axis_is_usage 2 "--axis" $FR import data/fran/fran_cut.vtk --axis 1 x -o "$T/x.fsg"
expect_exit fran_whole_region 0 "200 x 200 grid" $FR import data/fran/fran_cut.vtk --region whole -o "$T/w.fsg"
expect_exit fran_cells_region 0 "40 x 30 grid" $FR import data/fran/fran_cut.vtk --region 0:511,128:383 --rows 40 --cols 30 -o "$T/c.fsg"
# A region outside what a pre-cut scan holds has nothing to keep.
expect_exit region_outside_the_scan_fails 1 "no scanned sample" $FR import data/fran/fran_cut.vtk --region 0:20,0:20 -o "$T/x.fsg"
[ ! -e "$T/x.fsg" ] && ok failed_region_leaves_no_output || no failed_region_leaves_no_output

gzip -9 -c data/fran/fran_cut.vtk >"$T/fran.vtk.gz"
expect_exit vtk_gz_imports 0 "2205 valid samples" $FR import "$T/fran.vtk.gz" --axis 0 0 --rows 49 --cols 45 -o "$T/gz.fsg"
$FR import data/fran/fran_cut.vtk --axis 0 0 --rows 49 --cols 45 -o "$T/plain.fsg" >/dev/null 2>&1
cmp -s "$T/gz.fsg" "$T/plain.fsg" && ok gz_gives_the_same_grid || no gz_gives_the_same_grid
gzip -9 -c "$T/plain.obj" >"$T/plain.obj.gz"
head -c 20 "$T/fran.vtk.gz" >"$T/cut.vtk.gz"
expect_exit truncated_gz_fails 1 "ends early" $FR import "$T/cut.vtk.gz" -o "$T/x.fsg"
cp "$T/plain.obj" "$T/notgz.obj.gz"
expect_exit not_gzip_fails 1 "not a valid gzip" $FR import "$T/notgz.obj.gz" -o "$T/x.fsg"
gzip -9 -c "$T/bad.obj" >"$T/bad.obj.gz"
expect_exit gz_errors_name_the_line 1 "bad.obj.gz:4: face" $FR import "$T/bad.obj.gz" -o "$T/x.fsg"
# The limits that bound memory whatever a small .gz inflates to: 256 MiB of text, 2097152
# vertices.
head -c 270000000 /dev/zero | tr '\0' '#' | gzip -1 >"$T/text.obj.gz"
expect_exit gz_over_the_text_limit_fails 1 "text.obj.gz: inflates to more than the 256 MiB" $FR import "$T/text.obj.gz" -o "$T/x.fsg"
awk 'BEGIN { for (i = 0; i < 2097153; i++) print "v 0 0 0"; print "f 1 2 3" }' | gzip -1 >"$T/verts.obj.gz"
expect_exit mesh_over_the_vertex_limit_fails 1 "verts.obj.gz: 2097153 vertices, .*more than the 2097152" $FR import "$T/verts.obj.gz" -o "$T/x.fsg"
rm -f "$T/text.obj.gz" "$T/verts.obj.gz"
cp "$T/plain.obj" "$T/plain.stl.gz"
expect_exit unknown_gz_extension 1 "unknown mesh format" $FR import "$T/plain.stl.gz" -o "$T/x.fsg"

# The OBJ's own material: Fran as an OBJ (awk from her VTK: the same vertices, texture
# coordinates and faces) whose MTL names her image, in a folder whose name has a space,
# behind map_Kd options. The grid is the one --texture gives.
mkdir -p "$T/mtl/tex"
awk '{ for (i = 1; i <= NF; i++) tok[n++] = $i }
  END { for (i = 0; i < n; i++) {
    if (tok[i] == "POINTS") { np = tok[i + 1]; i += 3; for (k = 0; k < np; k++) { printf "v %s %s %s\n", tok[i], tok[i + 1], tok[i + 2]; i += 3 } i-- }
    else if (tok[i] == "POLYGONS") { nc = tok[i + 1]; i += 3; for (k = 0; k < nc; k++) { c = tok[i]; f[k] = "f"; for (j = 1; j <= c; j++) f[k] = f[k] " " (tok[i + j] + 1) "/" (tok[i + j] + 1); i += c + 1 } i-- }
    else if (tok[i] == "TEXTURE_COORDINATES") { i += 4; for (k = 0; k < np; k++) { printf "vt %s %s\n", tok[i], tok[i + 1]; i += 2 } i-- } }
    print "mtllib fran.mtl"; print "usemtl other"; print f[0]; print "usemtl skin"
    for (k = 1; k < nc; k++) print f[k] }' data/fran/fran_cut.vtk >"$T/mtl/fran.obj"
cp data/fran/fran_cut.png "$T/mtl/tex/fran skin.png"
printf 'newmtl other\nKd 1 0 0\nnewmtl skin\nKd 1 1 1\nmap_Kd -s 1 1 1 -bm 0.5 -clamp on tex/fran skin.png\n' >"$T/mtl/fran.mtl"
A="--axis 0 0 --rows 49 --cols 45"
expect_exit mtl_texture_is_followed 0 "colour from .*fran skin.png (map_Kd of material 'skin' in" $FR import "$T/mtl/fran.obj" $A -o "$T/mtl.fsg"
$FR import data/fran/fran_cut.vtk $A --texture data/fran/fran_cut.png -o "$T/tex.fsg" >/dev/null 2>&1
cmp -s "$T/mtl.fsg" "$T/tex.fsg" && ok mtl_texture_gives_the_texture_grid || no mtl_texture_gives_the_texture_grid
gzip -9 -c "$T/mtl/fran.obj" >"$T/mtl/franz.obj.gz"
expect_exit mtl_texture_of_obj_gz 0 "colour from" $FR import "$T/mtl/franz.obj.gz" $A -o "$T/mtlz.fsg"
cmp -s "$T/mtlz.fsg" "$T/tex.fsg" && ok obj_gz_mtl_gives_the_texture_grid || no obj_gz_mtl_gives_the_texture_grid
expect_exit quiet_import_has_no_note 0 "" $FR import "$T/mtl/fran.obj" $A --quiet -o "$T/q.fsg"
[ ! -s "$T/err" ] && ok quiet_import_prints_nothing_on_stderr || no quiet_import_prints_nothing_on_stderr
# --texture overrides the material (whose image is then not even looked for).
sed 's/fran skin.png/gone.png/' "$T/mtl/fran.mtl" >"$T/mtl/gone.mtl"
sed 's/^mtllib fran.mtl/mtllib gone.mtl/' "$T/mtl/fran.obj" >"$T/mtl/gone.obj"
expect_exit texture_overrides_the_material 0 "with colour" $FR import "$T/mtl/gone.obj" $A --texture data/fran/fran_cut.png -o "$T/ov.fsg"
! grep -q "gone.png" "$T/err" && cmp -s "$T/ov.fsg" "$T/tex.fsg" && ok texture_option_wins || no texture_option_wins
expect_exit missing_image_is_a_warning 0 "warning: .*gone.mtl:5: map_Kd: cannot read 'tex/gone.png'" $FR import "$T/mtl/gone.obj" $A -o "$T/g.fsg"
! grep -q "with colour" "$T/out" && ok missing_image_imports_without_colour || no missing_image_imports_without_colour
expect_exit no_material_skips_it 0 "" $FR import "$T/mtl/gone.obj" $A --no-material -o "$T/g.fsg"
[ ! -s "$T/err" ] && ok no_material_warns_of_nothing || no no_material_warns_of_nothing
sed 's/^mtllib fran.mtl/mtllib "no such.mtl"/' "$T/mtl/fran.obj" >"$T/mtl/nomtl.obj"
line=$(grep -n '^mtllib' "$T/mtl/nomtl.obj" | cut -d: -f1)
expect_exit missing_mtl_is_a_warning 0 "warning: .*nomtl.obj:$line: mtllib: cannot read 'no such.mtl'" $FR import "$T/mtl/nomtl.obj" $A -o "$T/g.fsg"
# mtllib may name several files: the one that is there and has the material serves.
sed 's/^mtllib fran.mtl/mtllib no_such.mtl fran.mtl/' "$T/mtl/fran.obj" >"$T/mtl/two.obj"
expect_exit mtllib_of_two_names_finds_the_second 0 "colour from .*fran skin.png" $FR import "$T/mtl/two.obj" $A -o "$T/two.fsg"
cmp -s "$T/two.fsg" "$T/tex.fsg" && grep -q "cannot read 'no_such.mtl'" "$T/err" && ok mtllib_names_are_tried_in_turn || no mtllib_names_are_tried_in_turn
sed 's/^usemtl skin/usemtl nothere/' "$T/mtl/fran.obj" >"$T/mtl/nomat.obj"
expect_exit missing_material_is_a_warning 0 "usemtl: no material 'nothere'" $FR import "$T/mtl/nomat.obj" $A -o "$T/g.fsg"
printf 'newmtl skin\nfrobnicate 3\nmap_Kd tex/fran skin.png\n' >"$T/mtl/odd.mtl"
sed 's/^mtllib fran.mtl/mtllib odd.mtl/' "$T/mtl/fran.obj" >"$T/mtl/odd.obj"
expect_exit unknown_mtl_statement_is_a_warning 0 "warning: .*odd.mtl:2: an unknown MTL statement" $FR import "$T/mtl/odd.obj" $A -o "$T/g.fsg"
for bad in 'map_Kd -s tex/x.png' 'map_Kd -zz 1 tex/x.png' 'map_Kd -o 1 2 3' 'newmtl'; do
  printf 'newmtl skin\nKd 1 1 1\n%s\n' "$bad" >"$T/mtl/bad.mtl"
  sed 's/^mtllib fran.mtl/mtllib bad.mtl/' "$T/mtl/fran.obj" >"$T/mtl/bad.obj"
  expect_exit "bad_mtl_${bad%% *}_${bad#* }_names_its_line" 1 "bad.mtl:3: " $FR import "$T/mtl/bad.obj" $A -o "$T/x.fsg"
done
[ ! -e "$T/x.fsg" ] && ok bad_mtl_leaves_no_output || no bad_mtl_leaves_no_output
printf 'P6\n1 1\n255\nabc' >"$T/mtl/tex/fran skin.png"
expect_exit unreadable_material_image_fails 1 "fran skin.png: not a PNG or JPEG" $FR import "$T/mtl/fran.obj" $A -o "$T/x.fsg"
cp data/fran/fran_cut.png "$T/mtl/tex/fran skin.png"
# fit MESH: the material's colours go beside the mask, and --json says where they came from.
expect_exit fit_mesh_follows_the_material 0 '"source": "material"' $FR fit "$T/mtl/fran.obj" $A --landmarks data/fran/fran.fsl -o "$T/fm.fsm" --json
[ -s "$T/fm_texture.png" ] && grep -q '^texture fm_texture.png$' "$T/fm.fsm" && ok fit_mesh_writes_the_material_colours || no fit_mesh_writes_the_material_colours

# Progress: a stage bar on a terminal (script(1) gives the run one), none with --quiet,
# none when stderr is not a terminal.
if command -v script >/dev/null 2>&1; then
  script -qc "$FR import data/fran/fran_cut.vtk --region whole --rows 40 --cols 40 -o $T/p.fsg" /dev/null >"$T/tty" 2>&1
  grep -q 'import: done .*6/6' "$T/tty" && ok import_draws_a_bar_on_a_terminal || no import_draws_a_bar_on_a_terminal
  script -qc "$FR import data/fran/fran_cut.vtk --region whole --rows 40 --cols 40 --quiet -o $T/p.fsg" /dev/null >"$T/tty" 2>&1
  ! grep -q '\[#' "$T/tty" && grep -q "40 x 40 grid" "$T/tty" && ok quiet_import_draws_no_bar || no quiet_import_draws_no_bar
  script -qc "$FR fit $T/mtl/fran.obj $A --landmarks data/fran/fran.fsl -o $T/fq.fsm" /dev/null >"$T/tty" 2>&1
  grep -q 'fit: done .*8/8' "$T/tty" && ok fit_mesh_draws_a_bar_on_a_terminal || no fit_mesh_draws_a_bar_on_a_terminal
else
  echo "skip import_draws_a_bar_on_a_terminal: no script(1)"
fi
$FR import data/fran/fran_cut.vtk --region whole --rows 40 --cols 40 -o "$T/p.fsg" >/dev/null 2>"$T/err"
! grep -q '\[' "$T/err" && ok no_bar_when_stderr_is_not_a_terminal || no no_bar_when_stderr_is_not_a_terminal

# The shipped ICT-FaceKit head (data/ict), turned to face +x (x' = z, z' = -x): the
# scanner finds the face looking along +x.
ICT=data/ict/generic_neutral_mesh.obj.gz
if [ -r "$ICT" ]; then
  gzip -dc "$ICT" | awk '/^v /{ printf "v %s %s %s\n", $4, $3, -$2; next } { print }' >"$T/ict_x.obj"
  expect_exit ict_facing_x_is_found 0 "face toward (1.0000, [-]*0.0000, [-]*0.0000)" $FR import "$T/ict_x.obj" --region whole -o "$T/ict.fsg"
  # Texture coordinates of 1.8e308 interpolate to inf (NaN on a 1 x 1 image: inf * 0):
  # every sample still takes the image's one colour (200, 100, 50), none reads outside it.
  echo iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAIAAACQd1PeAAAADElEQVR4nGM4kWIEAANWAV/oF4RSAAAAAElFTkSuQmCC | base64 -d >"$T/one.png"
  gzip -dc "$ICT" | sed 's/^vt .*/vt 1.7976931348623157e308 1.7976931348623157e308/' >"$T/vt_huge.obj"
  expect_exit huge_texcoords_import 0 "with colour" $FR import "$T/vt_huge.obj" --texture "$T/one.png" --region whole --rows 40 --cols 40 -o "$T/vt.fsg"
  other=$(awk 'NF == 6 && ($4 != "0.784313738" || $5 != "0.392156869" || $6 != "0.196078435")' "$T/vt.fsg" | wc -l)
  [ "$other" -eq 0 ] && ok huge_texcoords_sample_the_image || no "huge_texcoords_sample_the_image ($other samples of another colour)"
  # The head with 1000 copies of one large triangle in front: refused at once by the
  # scanner's work limit (the copies would be rasterised one after another), not after
  # seconds of scanning.
  { gzip -dc "$ICT"; echo "v -30 -30 15"; echo "v 30 -30 15"; echo "v 0 30 15"
    awk 'BEGIN { for (i = 0; i < 1000; i++) print "f -3 -2 -1" }'; } >"$T/copies.obj"
  expect_exit overlapping_copies_hit_the_work_limit 1 "copies.obj: triangles: up to triangle .* over 64 times .*work limit" $FR import "$T/copies.obj" --no-material -o "$T/x.fsg"
  # The refusal comes while the model and the views' renderer are still being made on their
  # threads: the exit waits for them (an exit under a thread creating its renderer crashed
  # about one run in two). Eight more runs, each must exit 1, not by a signal (two under
  # the sanitizers, where a run takes ten times as long).
  crashes=0 runs="1 2 3 4 5 6 7 8"
  [ -z "$FSP_SANITIZED" ] || runs="1 2"
  for i in $runs; do
    $FR import "$T/copies.obj" --no-material -o "$T/x.fsg" >/dev/null 2>&1; rc=$?
    [ $rc -eq 1 ] || crashes=$((crashes + 1))
  done
  [ $crashes -eq 0 ] && ok an_early_refusal_exits_cleanly_beside_the_detector_threads ||
    no "an_early_refusal_exits_cleanly_beside_the_detector_threads ($crashes of the runs did not exit 1)"
else
  no "ict_facing_x_is_found: no ICT-FaceKit mesh at $ICT (the project's own data)"
fi
exit 0
