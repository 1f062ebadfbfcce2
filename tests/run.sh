#!/bin/sh
# tests/run.sh BUILD [JOBS] — runs every cmocka suite, fuzz driver and CLI script built in
# BUILD, JOBS at a time (default 1; `make check` gives the number of cores), and prints
# their outputs in a fixed order and one closing line "check: N passed, N failed, N skipped"
# (cmocka's skips and the CLI scripts' "skip NAME" lines: a skip is never a pass).
# RUN_ONLY="test_a test_b ..." runs those suites alone (a build of a few of them);
# RUN_WRAP="qemu-aarch64" runs each suite through that command (make check-cross).
# Each item's header gives its wall and CPU (user + system) seconds, "== NAME (S s, cpu C s)",
# and a line "slowest: ..." before the closing line names the six that took the most CPU.
B=${1:-build}
J=${2:-1}
# run.sh --one BUILD DIR KIND NAME: runs one item into DIR/N.log and its exit code into
# DIR/N.rc, N the item's name with / as _ (what the parallel runs below call).
if [ "$1" = --one ]; then
  B=$2 dir=$3 kind=$4 name=$5
  out="$dir/$(echo "$name" | tr / _)"
  t0=$(date +%s.%N)
  case $kind in
    test) ${RUN_WRAP:-} "$name" ;;
    fuzz) "$name" "tests/fuzz/seeds/$(basename "$name")" ;;
    cli) FACERENDER="$B/facerender" BUILD="$B" FSP_SHARED_RUNS="$dir/shared" sh "$name" ;;
  esac >"$out.log" 2>&1
  rc=$?
  # wall seconds (GNU date's %N; a date without it gives whole seconds or none), then the
  # CPU seconds (user + system) of the item's processes, from the shell's `times` (its
  # second line: the children's, e.g. "1m2.50s 0m3.25s"), which load disturbs less
  echo "$t0 $(date +%s.%N)" | awk '{ d = $2 - $1; if (d == d + 0 && d >= 0) printf "%.1f\n", d }' >"$out.time"
  # (not in a pipe: a subshell's children are not this shell's)
  times >"$out.cpu"
  awk 'function s(t, m) { m = t; sub(/m.*/, "", m); sub(/^[0-9]*m/, "", t); sub(/s$/, "", t); return 60 * m + t }
       NR == 2 && NF == 2 { printf "%.1f\n", s($1) + s($2) }' "$out.cpu" >"$out.cpu1" && mv "$out.cpu1" "$out.cpu"
  echo $rc >"$out.rc"
  exit 0
fi

# LeakSanitizer (the sanitizer pass) ignores leaks allocated inside libOSMesa, and only
# those: Mesa keeps a small framebuffer record per context after OSMesaDestroyContext.
# tests/lsan.supp is the one place this is said.
LSAN_OPTIONS="suppressions=$(pwd)/tests/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export LSAN_OPTIONS

pass=0 fail=0 skip=0 failed_names=""
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

count() { # count OUTPUT-FILE: adds cmocka's PASSED/FAILED/SKIPPED totals
  p=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  f=$(sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  s=$(sed -n 's/^\[  SKIPPED \] \([0-9]*\) test.*/\1/p' "$1" | tail -n 1)
  pass=$((pass + ${p:-0})); fail=$((fail + ${f:-0})); skip=$((skip + ${s:-0}))
}

# What there is to run: KIND NAME lines, in the order the outputs are printed. Only
# binaries whose sources exist: a stale build/ may hold tests that were removed.
list() {
  if [ -n "${RUN_ONLY:-}" ]; then
    for t in $RUN_ONLY; do echo "test $B/$t"; done
    return
  fi
  for src in tests/test_*.c; do echo "test $B/$(basename "$src" .c)"; done
  for src in tests/fuzz/fuzz_*.c; do echo "fuzz $B/$(basename "$src" .c)"; done
  # (tests/cli_lib.sh is the prologue the scripts source, not a script)
  for s in tests/cli_*.sh; do [ -f "$s" ] && [ "$s" != tests/cli_lib.sh ] && echo "cli $s"; done
}
# Run in an order that keeps the cores busy to the end: the longest items first (RUN_FIRST,
# in that order: those that took the most CPU in either pass, as the "slowest:" lines of
# check-tests and check-san and docs/testing.md give them; test_fit is the longest of
# make check-cross's suites under qemu), then the other CLI scripts, then the rest.
RUN_FIRST=${RUN_FIRST-cli_landmarks.sh test_detect cli_export_holes.sh cli_hostile.sh cli_import.sh cli_au_learn.sh cli_render.sh cli_fit.sh test_export test_clip test_import test_landmark_detect test_fit}
list >"$dir/all"
for f in $RUN_FIRST; do grep " \(.*/\)\{0,1\}$f\$" "$dir/all"; done >"$dir/order"
grep '^cli ' "$dir/all" | grep -v -x -F -f "$dir/order" >>"$dir/order"
grep -v -x -F -f "$dir/order" "$dir/all" >>"$dir/order"
while read -r kind name; do
  [ "$kind" = cli ] || [ -x "$name" ] || continue
  printf '%s\n%s\n' "$kind" "$name"
done <"$dir/order" | tr '\n' '\0' | xargs -0 -n 2 -P "$J" sh tests/run.sh --one "$B" "$dir"

list >"$dir/items"
while read -r kind name; do
  log="$dir/$(echo "$name" | tr / _).log"
  rc=$(cat "$dir/$(echo "$name" | tr / _).rc" 2>/dev/null)
  if [ "$kind" != cli ] && [ ! -x "$name" ]; then
    echo "== $name: not built"; fail=$((fail + 1)); failed_names="$failed_names $name"; continue
  fi
  secs=$(cat "$dir/$(echo "$name" | tr / _).time" 2>/dev/null)
  cpu=$(cat "$dir/$(echo "$name" | tr / _).cpu" 2>/dev/null)
  echo "== $name${secs:+ ($secs s${cpu:+, cpu $cpu s})}"
  [ -n "$cpu" ] && echo "$cpu $name" >>"$dir/cpus"
  [ -n "$cpu" ] && cpu_sum=$(echo "${cpu_sum:-0} $cpu" | awk '{ printf "%.1f", $1 + $2 }')
  [ -n "$rc" ] || { echo "(no result: the run did not finish)"; fail=$((fail + 1)); failed_names="$failed_names $name"; continue; }
  case $kind in
  test)
    cat "$log"
    count "$log"
    if [ "$rc" -ne 0 ] && ! grep -q '^\[  FAILED  \]' "$log"; then
      fail=$((fail + 1)); failed_names="$failed_names $name"   # crashed before cmocka's summary
    elif [ "$rc" -ne 0 ]; then
      failed_names="$failed_names $name"
    fi ;;
  fuzz)
    if [ "$rc" -eq 0 ]; then pass=$((pass + 1)); tail -n 1 "$log"
    else fail=$((fail + 1)); failed_names="$failed_names $name"; cat "$log"; fi ;;
  cli)
    cat "$log"
    p=$(grep -c '^ok ' "$log"); f=$(grep -c '^not ok ' "$log"); s2=$(grep -c '^skip ' "$log")
    pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s2))
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then fail=$((fail + 1)); fi
    [ "$rc" -ne 0 ] && failed_names="$failed_names $name" ;;
  esac
done <"$dir/items"

# The items that took the most CPU, for whoever shortens the run (docs/testing.md, "Where
# the time goes"), and the CPU seconds of all of them.
[ -s "$dir/cpus" ] && echo "slowest: $(sort -rn "$dir/cpus" | head -n 6 | awk '{ printf "%s%s %s s", (NR > 1 ? ", " : ""), $2, $1 }') of cpu; all items ${cpu_sum} s of cpu"
[ -n "$failed_names" ] && echo "failing:$failed_names"
echo "check: $pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ] && [ -z "$failed_names" ]
