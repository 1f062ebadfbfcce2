#!/bin/sh
# tests/check_clip_simd.sh BUILD — the clip unit tests and the clipbench CLI tests again
# with the SIMD path capped (FSP_CLIP_SIMD, read by the tests' clipkit and by clipbench)
# at AVX2 and at portable, so a CPU with AVX-512 tests the paths narrower CPUs take. The
# unit tests at portable are check-vecext's: its build has no x86 path, so every test_clip
# test there runs the portable path (each test_clip run of a path, PER_PATH, runs in the
# plain run already); clipbench, which check-vecext does not build, runs at both caps.
B=${1:-build}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
st=0
for p in avx2 portable; do
  : >"$log"
  if { [ $p = portable ] || FSP_CLIP_SIMD=$p "$B/test_clip" >"$log" 2>&1; } &&
     FSP_CLIP_SIMD=$p BUILD="$B" sh tests/cli_clipbench.sh >>"$log" 2>&1 &&
     ! grep -q '^not ok ' "$log"; then
    skipped=$(sed -n 's/^\[  SKIPPED \] \([0-9]*\) test.*/\1/p' "$log")
    units=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' "$log")
    echo "clip with FSP_CLIP_SIMD=$p: $(grep -c '^ok ' "$log") CLI tests and ${units:-no (check-vecext runs them)} unit tests passed, $((${skipped:-0} + $(grep -c '^skip ' "$log"))) skipped"
  else
    cat "$log"
    echo "clip with FSP_CLIP_SIMD=$p: FAILED"
    st=1
  fi
done
exit $st
