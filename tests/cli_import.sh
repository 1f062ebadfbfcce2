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
  $FR import data/fran/fran_cut.vtk --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg"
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
exit 0
