#!/bin/sh
# Exported symbols of the shared library must all be granula_*, and the
# soname must be libgranula.so.MAJOR.
lib=$1; soname=$2
bad=$(nm -D --defined-only "$lib" | awk '$2 ~ /[TDBRVW]/ {print $3}' | grep -v '^granula_' | grep -v '^GRANULA_0$')
if [ -n "$bad" ]; then echo "FAIL: non-granula_ symbols exported from $lib:"; echo "$bad"; exit 1; fi
n=$(nm -D --defined-only "$lib" | grep -c ' granula_')
[ "$n" -gt 0 ] || { echo "FAIL: no granula_ symbols exported"; exit 1; }
got=$(objdump -p "$lib" | awk '/SONAME/ {print $2}')
[ "$got" = "$soname" ] || { echo "FAIL: soname is '$got', expected '$soname'"; exit 1; }
echo "symbols: $n granula_* exported, nothing else; soname $got"
