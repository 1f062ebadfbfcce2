#!/bin/sh
# tests/mutate.sh BUILD [LIST] — the mutation run (`make mutate`): each mutation of LIST
# (default tests/mutations.txt; format described there) is applied alone to a scratch copy
# of the tree in BUILD/mutate/tree, the suites it names are built there and run, and the
# mutation counts as caught when one of them fails (a non-zero exit, a "not ok" line, a
# crash or a timeout). A mutation that still passes is "missed". A search string that no
# longer matches its file exactly once, or a mutated tree that does not build, is an error,
# never counted as caught. The last line is "mutate: N of M caught".
#   MUTATE="P1 P2"  runs only the mutations whose name contains one of the words.
#   MUTATE_TIMEOUT  seconds a suite may run (default 600).
#   MUTATE_CHECK=1  checks only that every search string still matches once (no build).
B=${1:-build}
LIST=${2:-tests/mutations.txt}
T=$B/mutate/tree
J=${JOBS:-2}
TIMEOUT=${MUTATE_TIMEOUT:-600}
[ -f "$LIST" ] || { echo "mutate: $LIST: no such file"; exit 2; }
command -v perl >/dev/null || { echo "mutate: perl is needed to apply the mutations"; exit 2; }
if [ -z "${FSP_SHARED_DATA:-}" ]; then
  for c in ../shared/data ../../shared/data; do
    [ -d "$c" ] && { FSP_SHARED_DATA=$(cd "$c" && pwd); break; }
  done
fi
export FSP_SHARED_DATA

here=$(pwd)
# MUTATE_CHECK=1: only whether every search string still matches its file once.
if [ -n "${MUTATE_CHECK:-}" ]; then
  bad=0 n=0
  awk '/^name: /{ n = substr($0, 7) } /^file: /{ f = substr($0, 7) } /^find: /{ print n "\t" f "\t" substr($0, 7) }' "$here/$LIST" |
  { while IFS='	' read -r name file find; do
      n=$((n + 1))
      c=$(FIND="$find" perl -0777 -ne '$f = $ENV{FIND}; $f =~ s/\\n/\n/g; $f =~ s/\\t/\t/g;
            my $c = 0; my $i = 0; while (($i = index($_, $f, $i)) >= 0) { $c++; $i += length($f) } print $c' "$here/$file" 2>/dev/null)
      [ "$c" = 1 ] || { printf 'ERROR %s: the search string matches %s %s times (must be once): %s\n' "$name" "$file" "${c:-0}" "$find"; bad=$((bad + 1)); }
    done
    echo "mutate: $((n - bad)) of $n search strings match"; [ $bad -eq 0 ]; }
  exit
fi
# The scratch copy: the working tree (with its uncommitted changes) without build folders.
# A file is copied only when it differs from the copy's, and then with a fresh time, so
# that make rebuilds what a mutation of an earlier run left compiled.
here=$(pwd)
rm -rf "$B/mutate/stage"
mkdir -p "$T" "$B/mutate/stage"
tar --exclude=./build --exclude=./.git -cf - . | (cd "$B/mutate/stage" && tar xf -) || exit 2
(cd "$B/mutate/stage" && find . -type f) | while read -r f; do
  cmp -s "$B/mutate/stage/$f" "$T/$f" || { mkdir -p "$(dirname "$T/$f")"; cp "$B/mutate/stage/$f" "$T/$f"; }
done
rm -rf "$B/mutate/stage"
cd "$T" || exit 2
echo "mutate: building the unmutated tree in $T"
make -s -j"$J" WERROR=-Werror tests >../build.log 2>&1 </dev/null || { tail -n 20 ../build.log; echo "mutate: the unmutated tree does not build"; exit 2; }

total=0 caught=0 missed="" errors="" nomatch=""
# Each mutation is a block of KEY: VALUE lines (name, file, find, replace, suites) ending
# at a blank line or the end of the file; '#' lines are comments.
parse() {
  awk '
    /^#/ { next }
    /^[ \t]*$/ { if (n != "") print n "\t" f "\t" s; n = ""; next }
    /^name: / { n = substr($0, 7); next }
    /^file: / { f = substr($0, 7); next }
    /^suites: / { s = substr($0, 9); next }
    END { if (n != "") print n "\t" f "\t" s }
  ' "$here/$LIST"
}
# field NAME KEY: the value of KEY in mutation NAME's block (find and replace keep their
# spaces; \n and \t in them stand for a newline and a tab).
field() {
  awk -v want="$1" -v key="$2: " '
    /^#/ { next }
    /^[ \t]*$/ { inside = 0; next }
    /^name: / { inside = (substr($0, 7) == want); next }
    inside && index($0, key) == 1 { print substr($0, length(key) + 1); exit }
  ' "$here/$LIST"
}

run_suite() { # run_suite SUITE: 0 when it passes
  s=$1 envs=""
  case $s in *=*:*) envs=${s%%:*}; s=${s#*:} ;; esac
  case $s in
    test_*) env $envs timeout "$TIMEOUT" "build/$s" >"../suite.log" 2>&1 </dev/null ;;
    fuzz_*) env $envs timeout "$TIMEOUT" "build/$s" "tests/fuzz/seeds/$s" >"../suite.log" 2>&1 </dev/null ;;
    cli_*.sh) env $envs FACERENDER=build/facerender BUILD=build timeout "$TIMEOUT" sh "tests/$s" >"../suite.log" 2>&1 </dev/null &&
              ! grep -q '^not ok ' ../suite.log ;;
    *) echo "unknown suite $s" >../suite.log; return 2 ;;
  esac
}
target_of() { # the binaries a suite needs
  s=${1#*=*:}
  case $s in
    test_*|fuzz_*) echo "build/$s" ;;
    cli_*bench.sh) b=${s#cli_}; echo "build/facerender build/${b%.sh}" ;;
    cli_*.sh) echo "build/facerender" ;;
  esac
}

selected() { # selected NAME: whether MUTATE (words; empty: all) picks it
  [ -z "${MUTATE:-}" ] && return 0
  for p in $MUTATE; do case $1 in *"$p"*) return 0 ;; esac; done
  return 1
}

parse >../list.tsv
# The suites must pass on the unmutated tree, or every mutation would look caught.
mkdir -p ../logs
for s in $(while IFS='	' read -r name file suites; do
             selected "$name" && echo "$suites"
           done <../list.tsv | tr ' ' '\n' | sort -u); do
  run_suite "$s" || { cat ../suite.log; echo "mutate: $s fails on the unmutated tree"; exit 2; }
done
while IFS='	' read -r name file suites; do
  selected "$name" || continue
  total=$((total + 1))
  find=$(field "$name" find) repl=$(field "$name" replace)
  if [ ! -f "$here/$file" ]; then
    echo "ERROR $name: $file does not exist"; errors="$errors $name"; nomatch="$nomatch $name"; continue
  fi
  n=$(FIND="$find" perl -0777 -ne '$f = $ENV{FIND}; $f =~ s/\\n/\n/g; $f =~ s/\\t/\t/g;
        my $c = 0; my $i = 0; while (($i = index($_, $f, $i)) >= 0) { $c++; $i += length($f) } print $c' "$here/$file")
  if [ "$n" != 1 ]; then
    printf 'ERROR %s: the search string matches %s %s times (must be once): %s\n' "$name" "$file" "$n" "$find"
    errors="$errors $name"; nomatch="$nomatch $name"; continue
  fi
  FIND="$find" REPL="$repl" perl -0777 -pe 'BEGIN { $f = $ENV{FIND}; $r = $ENV{REPL};
        for ($f, $r) { s/\\n/\n/g; s/\\t/\t/g } }
        my $i = index($_, $f); substr($_, $i, length($f)) = $r;' "$here/$file" >"$file"
  targets=""
  for s in $suites; do targets="$targets $(target_of "$s")"; done
  start=$(date +%s)
  if ! make -s -j"$J" WERROR=-Werror $targets >../build.log 2>&1 </dev/null; then
    echo "ERROR $name: the mutated tree does not build:"; tail -n 5 ../build.log
    errors="$errors $name"
  else
    by=""
    for s in $suites; do run_suite "$s" || { by=$s; break; }; done
    if [ -n "$by" ]; then
      caught=$((caught + 1))
      what=$(sed -n 's/^\[  FAILED  \] \([a-z].*\)/\1/p; s/^not ok \(.*\)/\1/p' ../suite.log | head -n 1)
      echo "caught $name by $by${what:+: $what} ($(($(date +%s) - start)) s)"
    else
      missed="$missed $name"; echo "MISSED $name: $suites all pass ($(($(date +%s) - start)) s)"
    fi
  fi
  cp ../suite.log "../logs/$name.log" 2>/dev/null
  cp "$here/$file" "$file" # fresh mtime: the next build recompiles it
done <../list.tsv

[ -n "$missed" ] && echo "missed:$missed"
[ -n "$nomatch" ] && echo "search strings that no longer match (fix them in $LIST):$nomatch"
[ -n "$errors" ] && echo "errors:$errors"
echo "mutate: $caught of $total caught"
[ "$caught" -eq "$total" ]
