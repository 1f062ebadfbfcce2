#!/bin/sh
# tests/memcheck.sh BUILD — a subset of the command-line tests under valgrind memcheck:
# synth, fit (pinned, --texture-out), eval (and its --heatmap), pose, export (OBJ, PLY, glTF with morph targets,
# GLB), import (the shipped Fran scan), render (PNG and EXR), animate (three frames) and
# clipbench --polyhedron, plus failing runs (a bad grid, an output that is an input). Small
# sizes keep it to a minute or two. The drawing runs take Mesa's softpipe rasterizer
# (GALLIUM_DRIVER=softpipe): facerender makes the same OpenGL 3.3 core context and calls
# with it as with llvmpipe (--samples 1 on both), but nothing is JIT-compiled by LLVM,
# which under valgrind took some 13 s of CPU a run (about half of each). Fails on any memcheck error or definite leak; the only
# suppressions (tests/valgrind.supp) are for frames inside Mesa (libOSMesa, libgallium,
# libLLVM). The last line: "memcheck: N runs, E errors, L bytes definitely lost".
B=${1:-build}
FR="$B/facerender"
command -v valgrind >/dev/null 2>&1 || { echo "memcheck: valgrind is not installed (skipped)"; exit 0; }
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
runs=0 errors=0 lost=0 failed=""
vg() { # vg NAME EXPECTED-EXIT COMMAND...: one run under memcheck
  name=$1 want=$2; shift 2
  runs=$((runs + 1))
  valgrind --tool=memcheck --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite --suppressions=tests/valgrind.supp --log-file="$T/vg.log" \
    "$@" >"$T/out" 2>"$T/err"
  rc=$?
  e=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$T/vg.log" | tail -n 1)
  l=$(sed -n 's/.*definitely lost: \([0-9,]*\) bytes.*/\1/p' "$T/vg.log" | tail -n 1 | tr -d ,)
  errors=$((errors + ${e:-1})); lost=$((lost + ${l:-0}))
  if [ "${e:-1}" -ne 0 ] || [ "${l:-0}" -ne 0 ] || [ "$rc" -ne "$want" ]; then
    echo "not ok memcheck_$name (exit $rc, want $want; ${e:-?} errors, ${l:-0} bytes definitely lost)"
    sed 's/^/  /' "$T/err" | head -n 5
    grep -v '^==[0-9]*== *$' "$T/vg.log" | head -n 60 | sed 's/^/  /'
    failed="$failed $name"
  else
    echo "ok memcheck_$name"
  fi
}

vg synth 0 "$FR" synth -o "$T/f.fsg" --rows 40 --cols 40 --landmarks "$T/f.fsl"
vg fit_pinned_texture_out 0 "$FR" fit "$T/f.fsg" -o "$T/f.fsm" --landmarks "$T/f.fsl" --texture-out f.png --correct 1
vg eval 0 "$FR" eval "$T/f.fsm" "$T/f.fsg" --json
vg eval_heatmap 0 "$FR" eval "$T/f.fsm" "$T/f.fsg" --heatmap "$T/h.png" --quiet
vg pose 0 "$FR" pose "$T/f.fsm" --expr happiness -o "$T/p.fsm"
vg export_obj 0 "$FR" export "$T/f.fsm" -o "$T/e.obj" --resolution 20 20
vg export_ply 0 "$FR" export "$T/f.fsm" -o "$T/e.ply" --resolution 20 20 --au 12=1
vg export_gltf_morph_targets 0 "$FR" export "$T/f.fsm" -o "$T/e.gltf" --resolution 12 12 --morph-targets
vg export_glb 0 "$FR" export "$T/f.fsm" -o "$T/e.glb" --resolution 12 12
vg import_fran 0 "$FR" import data/fran/fran_cut.vtk --axis 0 0 --texture data/fran/fran_cut.png --rows 49 --cols 45 -o "$T/fran.fsg"
gzip -c data/fran/fran_cut.vtk >"$T/fran.vtk.gz"
vg import_head_scanner_gz 0 "$FR" import "$T/fran.vtk.gz" --region whole --rows 40 --cols 40 -o "$T/head.fsg"
export GALLIUM_DRIVER=softpipe
vg render_png 0 "$FR" render "$T/f.fsm" -o "$T/r.png" --size 32x32 --samples 1
vg render_exr_scan 0 "$FR" render "$T/f.fsm" -o "$T/r.exr" --size 32x32 --samples 1 --scan "$T/f.fsg"
printf 'facespline-seq 1\nfps 10\nkey 0 neutral smooth\nkey 0.2 friendly\n' >"$T/s.fsq"
mkdir "$T/a"
vg animate 0 "$FR" animate "$T/f.fsm" "$T/s.fsq" -o "$T/a/f_%02d.png" --size 24x24 --samples 1 --quiet
unset GALLIUM_DRIVER
printf 'v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nf 1 5 8 4\nf 2 3 7 6\nf 1 2 6 5\nf 4 8 7 3\nf 1 4 3 2\nf 5 6 7 8\n' >"$T/cube.obj"
printf '%s\n' '-5 0.25 -0.5 1 0 0' '-5 3 0 1 0 0' '0 0 0 1 0 0 -0.5 0.5' >"$T/lines.txt"
vg clipbench_polyhedron 0 "$B/clipbench" --polyhedron "$T/cube.obj" --lines "$T/lines.txt" --method all
# Failing runs free what they allocated too.
printf 'facespline-grid 1\nsize 2 2\n0 0 0\n1 0 0\n0 1\n' >"$T/bad.fsg"
vg fit_bad_grid 1 "$FR" fit "$T/bad.fsg" -o "$T/x.fsm"
vg render_missing_texture 1 "$FR" render "$T/f.fsm" -o "$T/x.png" --texture "$T/none.png"
vg fit_output_is_input 2 "$FR" fit "$T/f.fsg" -o "$T/f.fsg"

[ -n "$failed" ] && echo "failing:$failed"
echo "memcheck: $runs runs, $errors errors, $lost bytes definitely lost"
[ -z "$failed" ]
