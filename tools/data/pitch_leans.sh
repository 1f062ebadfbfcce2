#!/bin/sh
# tools/data/pitch_leans.sh — the constants of the head frame's pitch (tools/features/import.c:
# pitch_lines[].upright and PITCH_MIN), measured on ICT-FaceKit heads drawn afresh.
#
# usage: sh tools/data/pitch_leans.sh [DATA [N [SEED]]]
#   DATA  holds ict/ (default ../shared/data); N heads (default 24); SEED of the draw
#   (default 20261225). FACERENDER names the binary (default build/facerender), PYTHON the
#   interpreter (default python3; the standard library is enough).
#
# The heads: ICT-FaceKit's generic neutral plus its first five identity modes
# (DATA/ict/identity000-004.obj, each the neutral moved by one mode at unit weight), each
# weight drawn from N(0, 1) with Python's random.Random(SEED) — a draw of the model cut to
# its five largest modes, made by tools/data/make_testhead.py (kind head: upright in the
# mesh's axes, facing +z). None of them is a head any benchmark reports: ict-random's
# twenty draw all 100 modes, and the shared identity00N each carry one.
#
# Each head is imported as `fit MESH` and `import --region auto` do it, with
# FACERENDER_PITCH=1: the first quick view's line of raw leans (degrees, atan2(dz, dy) in
# the head frame, "-" for a line not seen on the surface) is the one kept. Printed: the
# leans of each head, then each line's mean and standard deviation over the heads (the
# table's upright values), the spread of the estimate points_pitch makes from them (the
# median over the lines of each lean less its mean), and twice that spread (PITCH_MIN).
set -eu
DATA=${1:-../shared/data}
N=${2:-24}
SEED=${3:-20261225}
FR=${FACERENDER:-build/facerender}
PY=${PYTHON:-python3}
HERE=$(dirname "$0")
I=$DATA/ict
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT INT TERM

"$PY" -c 'import random, sys
r = random.Random(int(sys.argv[2]))
for h in range(int(sys.argv[1])):
    print("draw%02d" % h, " ".join("%.4f" % r.gauss(0, 1) for m in range(5)))' "$N" "$SEED" >"$T/weights"

while read -r name w0 w1 w2 w3 w4; do
    "$PY" "$HERE/make_testhead.py" head "$I/generic_neutral_mesh.obj" "$I/vertex_indices.json" \
        "$T/$name.obj" "$T/$name.json" --neutral "$I/generic_neutral_mesh.obj" \
        --shape "$I/identity000.obj:$w0" --shape "$I/identity001.obj:$w1" \
        --shape "$I/identity002.obj:$w2" --shape "$I/identity003.obj:$w3" \
        --shape "$I/identity004.obj:$w4" >/dev/null
    if ! FACERENDER_PITCH=1 "$FR" import "$T/$name.obj" -o "$T/$name.fsg" --quiet >/dev/null 2>"$T/$name.err"; then
        echo "$name: import failed:" >&2
        cat "$T/$name.err" >&2
        exit 1
    fi
    leans=$(sed -n 's/^pitch: leans //p' "$T/$name.err" | head -n 1)
    if [ -z "$leans" ]; then
        echo "$name: no pitch estimate (was dlib used? is FACERENDER a build with dlib?)" >&2
        exit 1
    fi
    echo "$name $w0 $w1 $w2 $w3 $w4 leans $leans"
    rm -f "$T/$name.obj" "$T/$name.fsg"
done <"$T/weights" | tee "$T/leans"

"$PY" -c 'import statistics as st, sys
rows = [l.split()[7:] for l in open(sys.argv[1])]
lines = len(rows[0])
seen = [[float(r[k]) for r in rows if r[k] != "-"] for k in range(lines)]
mean = [st.mean(v) for v in seen]
for k in range(lines):
    print("line %d: mean %7.2f  sd %.2f  (%d heads)" % (k, mean[k], st.stdev(seen[k]), len(seen[k])))
est = [st.median([float(r[k]) - mean[k] for k in range(lines) if r[k] != "-"]) for r in rows]
sd = st.stdev(est)
print("estimate on the upright heads: sd %.2f, worst %.2f degrees" % (sd, max(abs(e) for e in est)))
print("upright: " + ", ".join("%.2f" % m for m in mean))
print("PITCH_MIN (twice the sd): %.2f" % (2 * sd))' "$T/leans"
