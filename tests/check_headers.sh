#!/bin/sh
# tests/check_headers.sh "CC FLAGS" HEADER... — every public header compiles on its own.
cc=$1; shift
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for h in "$@"; do
  inc=${h#include/}
  printf '#include <%s>\n#include <%s>\nint fsp_header_check_(void);\nint fsp_header_check_(void) { return 0; }\n' "$inc" "$inc" >"$tmp/h.c"
  $cc -c "$tmp/h.c" -o "$tmp/h.o" || { echo "header $h does not compile on its own"; exit 1; }
done
echo "headers: $# compile on their own (each included twice)"
