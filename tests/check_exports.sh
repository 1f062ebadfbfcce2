#!/bin/sh
# tests/check_exports.sh "CC CPPFLAGS" LIB... — only the contract leaves the libraries: every
# global symbol a library defines is either declared in a public header (include/) or is
# internal and named fspi_ (shared between files of one library, in no header a user sees).
# Anything else must be static.
cpp="$1"
shift
decl=$(mktemp)
trap 'rm -f "$decl"' EXIT
# The public headers after the preprocessor: no comments, so a name mentioned in a comment
# does not count as declared.
for h in include/facespline.h include/facespline/*.h; do
  $cpp -E -P -x c "$h" || exit 1
done >"$decl"
st=0 n=0
for lib in "$@"; do
  for s in $(nm -g --defined-only "$lib" | awk 'NF == 3 { print $3 }' | sort -u); do
    n=$((n + 1))
    case $s in
      fspi_*) continue ;;
      fsp_*) grep -qE "(^|[^A-Za-z0-9_])$s([^A-Za-z0-9_]|\$)" "$decl" && continue ;;
    esac
    echo "$lib: $s is exported but neither declared in include/ nor named fspi_"
    st=1
  done
done
[ $st -eq 0 ] && echo "exports: $n symbols of $*, each public or fspi_"
exit $st
