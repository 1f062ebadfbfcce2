#!/bin/sh
# tests/cli_import.sh — facerender import on the shipped Fran scan and on bad meshes.
FR=${FACERENDER:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
ok() { echo "ok $*"; }
no() { echo "not ok $*"; }
expect_exit() { # NAME CODE PATTERN COMMAND...
  name=$1 code=$2 pat=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err" "$T/out"; then ok "$name"
  else no "$name (exit $rc, want $code)"; sed 's/^/  /' "$T/err"; fi
}

expect_exit fran_imports 0 "2205 valid samples, with colour" \
  $FR import data/fran/fran_cut.vtk --axis 0 0 --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg"
head -n 2 "$T/fran.fsg" | grep -q '^size 49 45$' && ok fran_grid_has_the_scan_layout || no fran_grid_has_the_scan_layout
# Colours come from the texture: the grid's samples have six values.
[ "$(sed -n '5p' "$T/fran.fsg" | wc -w)" = 6 ] && ok fran_samples_have_colour || no fran_samples_have_colour
expect_exit fran_fits_pinned 0 '"param": "pinned"' \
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
cp "$T/plain.obj" "$T/plain.stl.gz"
expect_exit unknown_gz_extension 1 "unknown mesh format" $FR import "$T/plain.stl.gz" -o "$T/x.fsg"

# The shipped ICT-FaceKit head (data/ict), turned to face +x (x' = z, z' = -x): the
# scanner finds the face looking along +x.
ICT=data/ict/generic_neutral_mesh.obj.gz
if [ -r "$ICT" ]; then
  gzip -dc "$ICT" | awk '/^v /{ printf "v %s %s %s\n", $4, $3, -$2; next } { print }' >"$T/ict_x.obj"
  expect_exit ict_facing_x_is_found 0 "face toward (1.0000, [-]*0.0000, [-]*0.0000)" $FR import "$T/ict_x.obj" --region whole -o "$T/ict.fsg"
else
  no "ict_facing_x_is_found: no ICT-FaceKit mesh at $ICT (the project's own data)"
fi
exit 0
