#!/bin/sh
# Install into a DESTDIR, check the file list, the soname links and the .pc,
# link a program statically and dynamically through pkg-config, uninstall.
set -e
make=$1; version=$2; major=$3
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
$make --no-print-directory install PREFIX=/opt/gr DESTDIR="$root" >/dev/null
expect="/opt/gr/include/granula.h
/opt/gr/lib/libgranula.a
/opt/gr/lib/libgranula.so
/opt/gr/lib/libgranula.so.$major
/opt/gr/lib/libgranula.so.$version
/opt/gr/lib/pkgconfig/granula.pc"
got=$(cd "$root" && find . \( -type f -o -type l \) | sed 's|^\.||' | sort)
[ "$got" = "$expect" ] || { echo "FAIL: installed files differ:"; echo "$got"; exit 1; }
[ "$(readlink "$root/opt/gr/lib/libgranula.so.$major")" = "libgranula.so.$version" ] || { echo "FAIL: soname link"; exit 1; }
grep -q '^Requires.private: zlib' "$root/opt/gr/lib/pkgconfig/granula.pc"
grep -q '^Libs.private: -lm -pthread' "$root/opt/gr/lib/pkgconfig/granula.pc"
grep -q "^Version: $version" "$root/opt/gr/lib/pkgconfig/granula.pc"
# link against the installed copy (prefix redirected into DESTDIR)
pc="env PKG_CONFIG_PATH=$root/opt/gr/lib/pkgconfig pkg-config --define-prefix"
cat > "$root/t.c" <<'C'
#include <granula.h>
#include <string.h>
int main(void) {
  granula_ctx *c;
  if (granula_ctx_create(NULL, NULL, &c) != GRANULA_OK) return 1;
  int ok = strcmp(granula_version_string(), GRANULA_VERSION_STRING) == 0;
  granula_ctx_destroy(c);
  return ok ? 0 : 1;
}
C
cc -std=c11 "$root/t.c" -o "$root/t_static" $($pc --cflags granula) -L"$root/opt/gr/lib" -Wl,-Bstatic -lgranula -Wl,-Bdynamic $($pc --static --libs-only-l granula | sed 's/-lgranula//') -lz
"$root/t_static"
cc -std=c11 "$root/t.c" -o "$root/t_shared" $($pc --cflags --libs granula)
LD_LIBRARY_PATH="$root/opt/gr/lib" "$root/t_shared"
$make --no-print-directory uninstall PREFIX=/opt/gr DESTDIR="$root" >/dev/null
left=$(cd "$root" && find . \( -type f -o -type l \) -path './opt/*' | wc -l)
[ "$left" -eq 0 ] || { echo "FAIL: uninstall left $left files"; exit 1; }
echo "install: PREFIX/DESTDIR install, static and shared links through pkg-config, uninstall: ok"
