# tests/cli_lib.sh — the prologue every tests/cli_*.sh sources (`. "$(dirname "$0")/cli_lib.sh"`):
# FR (the facerender under test), a temporary folder T removed on exit, and the result
# lines tests/run.sh counts: "ok NAME", "not ok NAME" (a failure) and "skip NAME (why)"
# (neither a pass nor a failure), and `shared`, a run several scripts use made once.
# Helpers only one script uses stay in that script.
FR=${FACERENDER:-build/facerender}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
# st: 1 once bad() reported a failure, for the scripts that exit with it.
st=0

ok() { echo "ok $*"; }
no() { echo "not ok $*"; }
bad() { echo "not ok $1${2:+: $2}"; st=1; } # bad NAME [DETAIL]: a failure, and st=1
skip() { echo "skip $*"; }

check() { # check NAME COMMAND...: passes when the command succeeds
  name=$1; shift
  if "$@" >"$T/out" 2>"$T/err"; then ok "$name"; else no "$name"; sed 's/^/  /' "$T/err"; fi
}
expect_exit() { # expect_exit NAME CODE PATTERN COMMAND...: exit code and a stderr pattern
  name=$1 code=$2 pat=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err"; then ok "$name"
  else no "$name (exit $rc, want $code; stderr:)"; sed 's/^/  /' "$T/err"; fi
}
expect_exit_out() { # expect_exit_out NAME CODE PATTERN COMMAND...: as expect_exit, the pattern in stderr or stdout
  name=$1 code=$2 pat=$3; shift 3
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err" "$T/out"; then ok "$name"
  else no "$name (exit $rc, want $code)"; sed 's/^/  /' "$T/err"; fi
}
expect() { # expect NAME CODE PATTERN OUTPUT COMMAND...: exit CODE, stderr PATTERN, no OUTPUT
  name=$1 code=$2 pat=$3 outp=$4; shift 4
  "$@" >"$T/out" 2>"$T/err"; rc=$?
  if [ $rc -eq "$code" ] && grep -q -- "$pat" "$T/err" && [ ! -e "$outp" ]; then ok "$name"
  else no "$name (exit $rc, want $code; stderr:)"; sed 's/^/  /' "$T/err"; fi
}
no_temp() { # no_temp NAME DIR: no temporary file (a name starting with '.') left in DIR
  [ -z "$(ls -A "$2" | grep '^\.')" ] && ok "$1" || no "$1 ($(ls -A "$2" | grep '^\.'))"
}
shared() { # shared NAME ARGS...: `$FR ARGS -o DIR/NAME.fsm` run once for all the scripts of
  # one tests/run.sh run that ask for NAME with the same ARGS (run.sh gives the folder,
  # FSP_SHARED_RUNS; run alone, a script makes its own in $T): a script that finds NAME
  # taken waits for it. Sets SR to DIR/NAME: $SR.fsm, $SR.out, $SR.err and $SR.rc (the exit code).
  sr_name=$1; shift
  sr_dir=${FSP_SHARED_RUNS:-$T/shared}; mkdir -p "$sr_dir"; SR=$sr_dir/$sr_name
  if mkdir "$SR.lock" 2>/dev/null; then
    echo "$*" >"$SR.args"
    $FR "$@" -o "$SR.fsm" >"$SR.out" 2>"$SR.err"; echo $? >"$SR.rc.tmp" && mv "$SR.rc.tmp" "$SR.rc"
  else
    sr_wait=0; while [ ! -f "$SR.rc" ] && [ $sr_wait -lt 36000 ]; do sleep 0.1; sr_wait=$((sr_wait + 1)); done
  fi
  # the same name for another command would be a test's mistake: say so, and fail this
  # caller alone (its own SR in $T), not the scripts that asked as the run was made
  if [ "$(cat "$SR.args" 2>/dev/null)" != "$*" ]; then
    bad "shared_$sr_name" "asked for with '$*', made with '$(cat "$SR.args" 2>/dev/null)'"
    SR=$T/shared-mismatch-$sr_name; echo 1 >"$SR.rc"
  fi
  [ -f "$SR.rc" ] || echo 1 >"$SR.rc"
}
# mask_errors JSON TRUTH: "RMS E1 E2 E3 E4 WORST" for `fit MESH --json`'s report JSON and
# make_testhead.py's TRUTH.json: rms_closest, then the 3-D distances of the mask's surface
# at the Greville values of the four control points the points are pinned to (the JSON's
# mask_xyz, taken back to the mesh's coordinates by its frame) to the true right eye, left
# eye, right and left mouth corners, and the largest of them, all over the true eye distance
# (cli_bust.sh, cli_open_mouth.sh)
mask_errors() {
  awk '
  function vec(key,   at, s) { s = substr(js, index(js, "\"frame\": {")); at = index(s, "\"" key "\": [")
                               s = substr(s, at + length(key) + 5); return substr(s, 1, index(s, "]") - 1) }
  function mask(f,   at, s) { at = index(js, "\"" f "\": {"); s = substr(js, at)
                               at = index(s, "\"mask_xyz\": ["); s = substr(s, at + 13); return substr(s, 1, index(s, "]") - 1) }
  FNR == NR { js = js $0; next }
  /"(right|left)_(eye|mouth)": \[/ { key = $1; gsub(/[":\[ ]/, "", key); want = key; k = 0; next }
  want != "" && /^ *-?[0-9]/ { v = $1; gsub(/,/, "", v); t[want, ++k] = v + 0; if (k == 3) want = ""; next }
  /"iod":/ { v = $2; gsub(/,/, "", v); iod = v + 0 }
  END {
      n = split(vec("origin"), O, ", "); split(vec("x"), X, ", "); split(vec("y"), Y, ", "); split(vec("z"), Z, ", ")
      rms = substr(js, index(js, "\"rms_closest\": ") + 15) + 0
      split("right_eye left_eye right_mouth left_mouth", F, " ")
      out = sprintf("%.4f", rms / iod); worst = 0
      for (f = 1; f <= 4; f++) {
          split(mask(F[f]), M, ", "); d = 0
          for (c = 1; c <= 3; c++) { p = O[c] + M[1] * X[c] + M[2] * Y[c] + M[3] * Z[c]; d += (p - t[F[f], c]) ^ 2 }
          e = sqrt(d) / iod; if (e > worst) worst = e; out = out sprintf(" %.3f", e)
      }
      if (n != 3 || !(iod > 0)) { print "unreadable"; exit }
      printf "%s %.3f\n", out, worst
  }' "$1" "$2"
}
# lips_in_trim NAME MASK JSON P68: the mask's mouth trim against a head's 68 true points by
# tests/tools/mouth_trim.py: every outer lip point (48-59) outside the trim, the inner
# corners (60, 64) at most 0.25 knot spans outside it and the other inner lip points at
# most 0.10 (cli_bust.sh, cli_open_mouth.sh)
lips_in_trim() {
  if python3 tests/tools/mouth_trim.py "$2" "$3" "$4" >"$T/lips" 2>"$T/err"; then
    awk '{ out = $2 == "outside" ? $3 : 0 }
         $1 >= 48 && $1 <= 59 && $2 != "outside" { bad = bad " " $1 " inside" }
         ($1 == 60 || $1 == 64) && out > 0.25 { bad = bad " " $1 " " out " out" }
         $1 >= 61 && $1 <= 67 && $1 != 64 && out > 0.10 { bad = bad " " $1 " " out " out" }
         END { if (NR != 20) bad = bad " " NR " points"; if (bad != "") { print bad; exit 1 } }' "$T/lips" >"$T/bad" &&
      ok "$1" || no "$1 (knot spans:$(cat "$T/bad"))"
  else
    no "$1 (mouth_trim.py failed)"; sed 's/^/  /' "$T/err"
  fi
}
