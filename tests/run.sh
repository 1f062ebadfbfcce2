#!/bin/sh
# tests/run.sh BUILD — runs every cmocka suite, fuzz driver and CLI script built in BUILD
# and prints one closing line "check: N passed, N failed, N skipped".
B=${1:-build}
# LeakSanitizer (the sanitizer pass) ignores leaks allocated inside libOSMesa, and only
# those: Mesa keeps a small framebuffer record per context after OSMesaDestroyContext.
# tests/lsan.supp is the one place this is said.
LSAN_OPTIONS="suppressions=$(pwd)/tests/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export LSAN_OPTIONS
pass=0 fail=0 skip=0 failed_names=""
log=$(mktemp)
trap 'rm -f "$log"' EXIT

count() { # count OUTPUT-FILE: adds cmocka's PASSED/FAILED/SKIPPED totals
  p=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  f=$(sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  s=$(sed -n 's/^\[  SKIPPED \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  pass=$((pass + ${p:-0})); fail=$((fail + ${f:-0})); skip=$((skip + ${s:-0}))
}

# Only binaries whose sources exist: a stale build/ may hold tests that were removed.
for src in tests/test_*.c; do
  t="$B/$(basename "$src" .c)"
  [ -x "$t" ] || { echo "== $t: not built"; fail=$((fail + 1)); failed_names="$failed_names $t"; continue; }
  echo "== $t"
  "$t" >"$log" 2>&1; rc=$?
  cat "$log"
  count "$log"
  if [ $rc -ne 0 ] && ! grep -q '^\[  FAILED  \]' "$log"; then
    fail=$((fail + 1)); failed_names="$failed_names $t"   # crashed before cmocka's summary
  elif [ $rc -ne 0 ]; then
    failed_names="$failed_names $t"
  fi
done

for src in tests/fuzz/fuzz_*.c; do
  n=$(basename "$src" .c)
  z="$B/$n"
  [ -x "$z" ] || { echo "== $z: not built"; fail=$((fail + 1)); failed_names="$failed_names $z"; continue; }
  echo "== $z"
  if "$z" "tests/fuzz/seeds/$n" >"$log" 2>&1; then pass=$((pass + 1)); tail -n 1 "$log"
  else fail=$((fail + 1)); failed_names="$failed_names $z"; cat "$log"; fi
done

for s in tests/cli_*.sh; do
  [ -f "$s" ] || continue
  echo "== $s"
  FACERENDER="$B/facerender" BUILD="$B" sh "$s" >"$log" 2>&1; rc=$?
  cat "$log"
  p=$(grep -c '^ok ' "$log"); f=$(grep -c '^not ok ' "$log"); s2=$(grep -c '^skip ' "$log")
  pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s2))
  if [ $rc -ne 0 ] && [ "$f" -eq 0 ]; then fail=$((fail + 1)); fi
  [ $rc -ne 0 ] && failed_names="$failed_names $s"
done

[ -n "$failed_names" ] && echo "failing:$failed_names"
echo "check: $pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ] && [ -z "$failed_names" ]
