#!/bin/sh
# tests/cli_export_holes.sh — the exported holes follow the trim curves on masks fitted to
# real heads: the shipped ICT head and Fran, each plain (--refine none) and refined (the
# mesh default, mouth and eyes at 2 levels), checked by `test_export --holes` at every
# resolution up to 40 x 40 and a sample of the rest of export's range (at most 5 % of the
# outline's vertices turning by more than 45 degrees, every crossed triangle cut exactly,
# the triangles' area the domain's less the holes').
. "$(dirname "$0")/cli_lib.sh"
B=${BUILD:-build}
if [ -n "$FSP_SANITIZED" ]; then echo "skip export_holes_fitted (slow under the sanitizers: test_export checks the synthetic face)"; exit 0; fi
masks=""
for c in "ict:data/ict/generic_neutral_mesh.obj.gz" "fran:data/fran/fran_cut.vtk"; do
  n=${c%%:*} f=${c#*:}
  for r in none default; do
    if [ "$n-$r" = ict-default ]; then
      # the ICT head's default fit: the run cli_fit.sh and cli_refine.sh check, made once
      shared ict_head fit data/ict/generic_neutral_mesh.obj.gz --json
      if [ "$(cat "$SR.rc")" = 0 ]; then cp "$SR.fsm" "$T/$n-$r.fsm"; masks="$masks $T/$n-$r.fsm"
      else echo "not ok export_holes_fit_$n-$r"; sed 's/^/  /' "$SR.err"; fi
      continue
    fi
    if [ "$r" = none ]; then set -- --refine none; else set --; fi
    if $FR fit "$f" -o "$T/$n-$r.fsm" --quiet "$@" >"$T/out" 2>"$T/err"; then masks="$masks $T/$n-$r.fsm"
    else echo "not ok export_holes_fit_$n-$r"; sed 's/^/  /' "$T/err"; fi
  done
done
grep -q '^overlay' "$T/ict-default.fsm" && ! grep -q '^overlay' "$T/ict-none.fsm" && echo "ok export_holes_masks_refined_and_plain" || echo "not ok export_holes_masks_refined_and_plain"
if "$B/test_export" --holes $masks >"$T/out" 2>&1; then
  echo "ok export_holes_fitted_follow_the_curves"; grep -E 'worst|^(11 x 14|61 x 79|1024 x 1024):|chord' "$T/out" | sed "s|$T/||; s/^/  /"
else
  echo "not ok export_holes_fitted_follow_the_curves"; sed 's/^/  /' "$T/out" | tail -n 20
fi
