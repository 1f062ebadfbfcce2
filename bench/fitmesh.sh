#!/bin/sh
# bench/fitmesh.sh — the wall time of `facerender fit MESH -o MASK.fsm --quiet` as a user
# runs it (the mesh read, the head frame, dlib's model load, the views, the fit and the
# refinement, the mask written), N runs each of:
#   this   the facerender given (default build/facerender), every core the machine offers;
#   1core  the same binary held to one core (taskset -c 0): every thread's work in turn,
#          the reference measured in the same run (what the threads buy, and that one core
#          works);
#   ref    with --ref OLD, another facerender (e.g. a build of an earlier commit).
# The runs alternate (this, 1core, ref, this, ...) so that a machine busy with other work
# slows each alike; each line gives the median wall, the median user and sys CPU, and the
# ratio of its median to this's. The masks of every run must be the same file (cmp): the
# line "masks: identical" says they are. Then the stage times of one more run of this
# (FACERENDER_TIMES): for each stage the wall time since start and the CPU of the thread
# that ran it, the model's load and the renderer's warm-up on their own threads.
#
# usage: sh bench/fitmesh.sh [-n N] [--ref OLD_FACERENDER] [--facerender FR] [--no-1core]
#                            [--fifo] [MESH...]
#   N runs each (default 5); MESH defaults to DATA/ict/identity002.obj with DATA
#   $FSP_SHARED_DATA, else ../shared/data. Needs GNU date (%N) and /usr/bin/time.
#   --fifo runs every command under `chrt -f 50` (the real-time FIFO class, root only): on a
#   machine busy with other work each run takes the cores it uses before them (the caches,
#   the memory and the host are still shared, so it is close to the idle figure, not it);
#   the first line says so.
# Run from the top of the source tree after `make`.
set -e
N=5 REF= ONE=1 FIFO= D=${FSP_SHARED_DATA:-../shared/data} FR=${FACERENDER:-build/facerender}
while [ $# -gt 0 ]; do
  case $1 in
  -n) N=$2; shift 2 ;;
  --ref) REF=$2; shift 2 ;;
  --facerender) FR=$2; shift 2 ;;
  --no-1core) ONE=0; shift ;;
  --fifo) FIFO="chrt -f 50"; shift ;;
  -*) echo "usage: $0 [-n N] [--ref OLD_FACERENDER] [--facerender FR] [--no-1core] [--fifo] [MESH...]" >&2; exit 2 ;;
  *) break ;;
  esac
done
[ $# -gt 0 ] || set -- "$D/ict/identity002.obj"
for f in "$FR" $REF; do
  [ -x "$f" ] || { echo "fitmesh: $f: no such program (make first)" >&2; exit 1; }
done
if [ -n "$FIFO" ] && ! $FIFO true 2>/dev/null; then
  echo "fitmesh: --fifo: chrt -f 50 is refused here (it needs root and chrt)" >&2
  exit 1
fi
if [ "$ONE" = 1 ] && ! command -v taskset >/dev/null 2>&1; then
  echo "fitmesh: no taskset: the 1core row is left out" >&2
  ONE=0
fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM

# one run: "$T/$2.wall" gets the wall seconds, "$T/$2.cpu" user and sys; the mask $T/$2.fsm
run() { # kind mesh
  kind=$1 mesh=$2
  case $kind in
  this) set -- $FIFO "$FR" ;;
  1core) set -- $FIFO taskset -c 0 "$FR" ;;
  ref) set -- $FIFO "$REF" ;;
  esac
  t0=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$T/cpu" "$@" fit "$mesh" -o "$T/$kind.fsm" --quiet >/dev/null 2>"$T/err" ||
    { echo "fitmesh: $kind: fit $mesh failed:" >&2; cat "$T/err" >&2; exit 1; }
  t1=$(date +%s.%N)
  echo "$t0 $t1" | awk '{ printf "%.4f\n", $2 - $1 }' >> "$T/$kind.wall"
  cat "$T/cpu" >> "$T/$kind.cpu"
  if [ -f "$T/first.fsm" ]; then
    cmp -s "$T/first.fsm" "$T/$kind.fsm" || echo "$kind" >> "$T/differ"
  else
    cp "$T/$kind.fsm" "$T/first.fsm"
  fi
}

median() { # file [column]
  awk -v c="${2:-1}" '{ print $c }' "$1" | sort -n | awk '{ v[NR] = $1 } END {
    if (NR % 2) printf "%.3f", v[(NR + 1) / 2]; else printf "%.3f", (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}

kinds=this
[ "$ONE" = 1 ] && kinds="$kinds 1core"
[ -n "$REF" ] && kinds="$kinds ref"
echo "fitmesh: $N runs each, alternating ($kinds); $(nproc) cores; load average $(cut -d' ' -f1-3 /proc/loadavg)${FIFO:+; every run under $FIFO}"
for mesh in "$@"; do
  rm -f "$T"/*.wall "$T"/*.cpu "$T"/first.fsm "$T"/differ
  i=0
  while [ $i -lt "$N" ]; do
    for k in $kinds; do run "$k" "$mesh"; done
    i=$((i + 1))
  done
  echo "$(basename "$mesh"):"
  base=$(median "$T/this.wall")
  for k in $kinds; do
    m=$(median "$T/$k.wall")
    printf '  %-6s wall median %6.3f s  (user %.2f s, sys %.2f s)  ratio to this %.2f  runs:' "$k" "$m" \
      "$(median "$T/$k.cpu" 1)" "$(median "$T/$k.cpu" 2)" "$(echo "$m $base" | awk '{ print $1 / $2 }')"
    tr '\n' ' ' < "$T/$k.wall"
    echo
  done
  if [ -f "$T/differ" ]; then
    echo "  masks: DIFFER ($(sort -u "$T/differ" | tr '\n' ' ')against the first run)"
  else
    echo "  masks: identical ($N x $(echo $kinds | wc -w) runs)"
  fi
  echo "  stages of one more run of this (wall since start, CPU of the thread that ran it):"
  FACERENDER_TIMES=1 $FIFO "$FR" fit "$mesh" -o "$T/this.fsm" --quiet 2>&1 >/dev/null | awk '
    /^time: / {
      line = substr($0, 7); w = index(line, " wall ")
      name = substr(line, 1, w - 1); sub(/ +$/, "", name)
      n = split(substr(line, w), f, " +")
      for (k = 1; k <= n; k++) { if (f[k] == "wall") wall = f[k + 1]; if (f[k] == "thread") th = f[k + 1] }
      key = name; seen[key]++; if (seen[key] > 1) key = key " (" seen[key] ")"
      printf "    %-30s at %7.0f ms   thread CPU %7.0f ms\n", key, wall, th
    }'
done
