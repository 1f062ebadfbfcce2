#!/bin/sh
# tests/cli_clipbench.sh — clipbench --polyhedron FILE.obj --lines FILE on a cube with
# hand-computed answers, and the refusal (exit 1, file and line named) of bad OBJ files.
B=${BUILD:-build}
CB="$B/clipbench"
. "$(dirname "$0")/cli_lib.sh"
t=$T

if [ ! -x "$CB" ]; then echo "skip clipbench (not built)"; exit 0; fi

cat > "$t/cube.obj" <<'OBJ'
# the cube [-1, 1]^3, faces counter-clockwise from outside
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 5 8 4
f 2 3 7 6
f 1 2 6 5
f 4 8 7 3
f 1 4 3 2
f 5 6 7 8
OBJ
printf '%s\r\n' '# px py pz dx dy dz [t0 t1]' '-5 0.25 -0.5 1 0 0' '-5 3 0 1 0 0' \
  '0 0 0 1 0 0 -0.5 0.5' '' '1 1 1 1 1 -1' > "$t/lines.txt"

if "$CB" --polyhedron "$t/cube.obj" --lines "$t/lines.txt" > "$t/out.csv" 2> "$t/err"; then
  ok clipbench_polyhedron_runs
else
  bad clipbench_polyhedron_runs "$(cat "$t/err")"
fi
head -n 1 "$t/out.csv" | grep -qx 'method,line,hit,t_in,t_out,facet_in,facet_out' \
  && ok clipbench_polyhedron_header || bad clipbench_polyhedron_header
# 4 lines x 7 rows (5 methods, 2 batches) + header
[ "$(wc -l < "$t/out.csv")" -eq 29 ] && ok clipbench_polyhedron_row_per_line_and_method \
  || bad clipbench_polyhedron_row_per_line_and_method "$(wc -l < "$t/out.csv") rows"
# Hand-computed: line 2 of the file enters face 0 (-x) at t = 4 and leaves face 1 at 6.
n=$(grep -c ',2,1,4,6,0,1$' "$t/out.csv")
[ "$n" -eq 7 ] && ok clipbench_polyhedron_through_line || bad clipbench_polyhedron_through_line "$n of 7"
n=$(grep -c ',3,0,nan,nan,-1,-1$' "$t/out.csv")
[ "$n" -eq 7 ] && ok clipbench_polyhedron_miss || bad clipbench_polyhedron_miss "$n of 7"
n=$(grep -c ',4,1,-0.5,0.5,-1,-1$' "$t/out.csv")
[ "$n" -eq 7 ] && ok clipbench_polyhedron_segment_inside || bad clipbench_polyhedron_segment_inside "$n of 7"
n=$(grep -c ',6,1,0,0,' "$t/out.csv")
[ "$n" -eq 7 ] && ok clipbench_polyhedron_vertex_touch || bad clipbench_polyhedron_vertex_touch "$n of 7"
n=$(grep -c '^[a-z_]*_batch,' "$t/out.csv")
[ "$n" -eq 8 ] && ok clipbench_polyhedron_batch_rows || bad clipbench_polyhedron_batch_rows "$n of 8"
"$CB" --polyhedron "$t/cube.obj" --lines "$t/lines.txt" --method cyrus_beck_simd_batch \
  --csv "$t/b.csv" && [ "$(grep -c '^cyrus_beck_simd_batch,' "$t/b.csv")" -eq 4 ] \
  && ok clipbench_polyhedron_batch_method || bad clipbench_polyhedron_batch_method
"$CB" --polyhedron "$t/cube.obj" --lines "$t/lines.txt" --method walk --csv "$t/w.csv" \
  && [ "$(grep -c '^walk,' "$t/w.csv")" -eq 4 ] && [ "$(wc -l < "$t/w.csv")" -eq 5 ] \
  && ok clipbench_polyhedron_one_method || bad clipbench_polyhedron_one_method

# expect_fail NAME FILE PATTERN: exit 1 and a message naming FILE and matching PATTERN.
expect_fail() {
  "$CB" --polyhedron "$2" --lines "$t/lines.txt" > "$t/o" 2> "$t/e"; rc=$?
  if [ $rc -eq 1 ] && grep -q "$3" "$t/e"; then ok "$1"; else bad "$1" "rc $rc: $(cat "$t/e")"; fi
}
sed '$d' "$t/cube.obj" > "$t/open.obj"
expect_fail clipbench_open_obj "$t/open.obj" "open.obj:[0-9]*: face [0-9]*: .*not closed"
sed 's/^v 1 1 1$/v 0.5 0.5 0.5/' "$t/cube.obj" > "$t/dent.obj"
expect_fail clipbench_nonplanar_obj "$t/dent.obj" "dent.obj:1[0-9]: face [0-9]*: .*off the plane"
sed 's/^f 2 3 7 6$/f 2 6 7 3/' "$t/cube.obj" > "$t/wind.obj"
expect_fail clipbench_winding_obj "$t/wind.obj" "wind.obj:1[0-9]: face [0-9]*:.*winding"
sed 's/^f 5 6 7 8$/f 5 6 7 9/' "$t/cube.obj" > "$t/range.obj"
expect_fail clipbench_index_out_of_range "$t/range.obj" "range.obj:15: face: vertex index 9 is outside 1..8"
sed 's/^v 1 1 -1$/v 1 nan -1/' "$t/cube.obj" > "$t/nan.obj"
expect_fail clipbench_nan_obj "$t/nan.obj" "nan.obj:4: v: .*not finite"
printf 'v 0 0 0\nv 1 0 0 junk\n' > "$t/junk.obj"
expect_fail clipbench_trailing_garbage "$t/junk.obj" "junk.obj:2: v: "
: > "$t/empty.obj"
expect_fail clipbench_empty_obj "$t/empty.obj" "empty.obj.*no vertex"
expect_fail clipbench_missing_obj "$t/nothere.obj" "nothere.obj: No such file"
printf '0 0 0 1 0\n' > "$t/badlines.txt"
"$CB" --polyhedron "$t/cube.obj" --lines "$t/badlines.txt" > "$t/o" 2> "$t/e"
[ $? -eq 1 ] && grep -q "badlines.txt:1: expected 6 numbers" "$t/e" && ok clipbench_bad_lines_file \
  || bad clipbench_bad_lines_file "$(cat "$t/e")"
"$CB" --hits sometimes > "$t/o" 2> "$t/e"
[ $? -eq 2 ] && ok clipbench_usage_error || bad clipbench_usage_error
# A tiny sweep: CSV columns and the SVG.
"$CB" --family T --sizes 4,8 --lines 200 --time-lines 100 --repeats 1 --verify --degenerate 90 \
  --csv "$t/s.csv" --svg "$t/s.svg" --quiet > /dev/null 2> "$t/e" \
  && head -n 1 "$t/s.csv" | grep -q '^method,family,facets,lines,hits,ns_per_line,ns_per_facet,mismatches' \
  && [ "$(grep -v '^embree' "$t/s.csv" | grep -c ',0,[0-9.]*$')" -eq 14 ] && grep -q '</svg>' "$t/s.svg" \
  && ok clipbench_sweep_csv_svg || bad clipbench_sweep_csv_svg "$(cat "$t/e")"
# --best: the fastest repeat, a row like the median's.
"$CB" --family T --sizes 8 --lines 50 --repeats 3 --best --quiet > "$t/best.csv" 2> "$t/e" \
  && grep -q '^walk,T,8,50,[0-9]*,[0-9.]*,' "$t/best.csv" && ok clipbench_best \
  || bad clipbench_best "$(cat "$t/e")"
# --simd: every path the CPU has gives the cube's answers of the default path; a name that
# is no path, or a path this CPU lacks, is a usage error.
for p in portable avx2 avx512; do
  "$CB" --polyhedron "$t/cube.obj" --lines "$t/lines.txt" --method cyrus_beck_simd \
    --simd $p > "$t/p.csv" 2> "$t/e"; rc=$?
  if [ $rc -ne 0 ]; then
    if [ $rc -eq 2 ] && grep -q "has no $p path" "$t/e"; then ok "clipbench_simd_${p}_absent"
    else bad "clipbench_simd_$p" "rc $rc: $(cat "$t/e")"; fi
    continue
  fi
  grep '^cyrus_beck_simd,' "$t/out.csv" > "$t/want.csv"
  grep '^cyrus_beck_simd,' "$t/p.csv" | cmp -s - "$t/want.csv" && [ -s "$t/want.csv" ] \
    && ok "clipbench_simd_$p" || bad "clipbench_simd_$p" "$(diff "$t/p.csv" "$t/want.csv")"
done
FSP_CLIP_SIMD=sse9 "$CB" --family T --sizes 8 --lines 10 > "$t/o" 2> "$t/e"
[ $? -eq 2 ] && grep -q "FSP_CLIP_SIMD: 'sse9' is not auto, portable, avx2 or avx512" "$t/e" \
  && ok clipbench_simd_env_unknown || bad clipbench_simd_env_unknown "$(cat "$t/e")"
"$CB" --simd sse9 > "$t/o" 2> "$t/e"
[ $? -eq 2 ] && grep -q "'sse9' is not auto, portable, avx2 or avx512" "$t/e" \
  && ok clipbench_simd_unknown || bad clipbench_simd_unknown "$(cat "$t/e")"
"$CB" --family T,S --sizes 8,16,40 --lines 300 --time-lines 10 --repeats 1 --verify \
  --degenerate 90 --simd portable --csv "$t/v.csv" --quiet > /dev/null 2> "$t/e" \
  && [ "$(grep -c '^cyrus_beck_simd,.*,0,[0-9.]*$' "$t/v.csv")" -eq 6 ] \
  && [ "$(grep -c '^cyrus_beck_simd_batch,.*,0,[0-9.]*$' "$t/v.csv")" -eq 6 ] \
  && ok clipbench_simd_portable_verifies || bad clipbench_simd_portable_verifies "$(cat "$t/e")"
# Family E, on request: its rows, verified; a fourth family is a usage error.
"$CB" --family E --sizes 8,64 --lines 300 --time-lines 10 --repeats 1 --verify --degenerate 90 \
  --csv "$t/e.csv" --quiet > /dev/null 2> "$t/e" \
  && [ "$(grep -v '^embree' "$t/e.csv" | grep -c '^[a-z_]*,E,[0-9]*,300,.*,0,[0-9.]*$')" -eq 14 ] \
  && ok clipbench_family_e || bad clipbench_family_e "$(cat "$t/e")"
# Embree's rows when the build has Embree (clipbench --help says which), with their
# mismatches counted; else none.
"$CB" --family T --sizes 8 --lines 100 --time-lines 10 --repeats 1 --verify --degenerate 9 \
  --csv "$t/em.csv" --quiet > /dev/null 2> "$t/e"
if "$CB" --help 2>&1 | grep -q 'built without Embree'; then
  ! grep -q '^embree' "$t/em.csv" && ok clipbench_no_embree_rows || bad clipbench_no_embree_rows
else
  [ "$(grep -c '^embree,T,8,100,[0-9]*,[0-9.]*,[0-9.]*,[0-9]*,' "$t/em.csv")" -eq 1 ] \
    && [ "$(grep -c '^embree_robust,T,8,100,[0-9]*,[0-9.]*,[0-9.]*,[0-9]*,' "$t/em.csv")" -eq 1 ] \
    && ok clipbench_embree_rows || bad clipbench_embree_rows "$(cat "$t/em.csv" "$t/e")"
fi
"$CB" --family T,S,E,T > "$t/o" 2> "$t/e"
[ $? -eq 2 ] && grep -q "is not a list of T, S and E" "$t/e" && ok clipbench_four_families \
  || bad clipbench_four_families "$(cat "$t/e")"
exit $st
