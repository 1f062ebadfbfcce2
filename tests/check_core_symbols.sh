#!/bin/sh
# tests/check_core_symbols.sh LIB — the core library allocates nothing, prints nothing,
# touches no file and never exits.
lib=$1
bad=$(nm -u "$lib" | awk '{print $NF}' | grep -E '^(malloc|calloc|realloc|free|printf|fprintf|vfprintf|puts|fputs|putchar|fopen|fclose|fwrite|fread|open|write|exit|_exit|abort|perror)$' | sort -u)
if [ -n "$bad" ]; then
  echo "$lib calls: $bad"
  exit 1
fi
echo "symbols: $lib calls no allocation, printing, file or exit function"
