#!/bin/sh
# tests/check_man.sh PAGE... — each man page is clean mdoc under groff's warnings.
st=0 n=0
for m in "$@"; do
  [ -f "$m" ] || continue
  n=$((n + 1))
  out=$(groff -mdoc -Tutf8 -ww -z "$m" 2>&1)
  if [ -n "$out" ]; then echo "$m:"; echo "$out"; st=1; fi
done
[ $st -eq 0 ] && echo "man: $n pages clean under groff -mdoc -ww"
exit $st
