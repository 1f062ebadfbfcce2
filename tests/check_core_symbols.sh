#!/bin/sh
# tests/check_core_symbols.sh LIB — the core library allocates nothing, prints nothing,
# touches no file and never exits. NM names the nm to use (a cross nm for a cross build).
lib=$1
NM=${NM:-nm}
command -v "$NM" >/dev/null 2>&1 || { echo "symbols: $NM not found"; exit 1; }
bad=$($NM -u "$lib" | awk '{print $NF}' | grep -E '^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|strdup|printf|fprintf|vfprintf|__printf_chk|__fprintf_chk|__vfprintf_chk|puts|fputs|fputc|putc|putchar|fflush|perror|fopen|fclose|fwrite|fread|fgets|fgetc|getc|fseek|ftell|open|read|write|close|exit|_exit|_Exit|quick_exit|atexit|abort)$' | sort -u)
if [ -n "$bad" ]; then
  echo "$lib calls: $bad"
  exit 1
fi
echo "symbols: $lib calls no allocation, printing, file or exit function"
