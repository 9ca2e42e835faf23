#!/usr/bin/env python3
"""Regenerate (or check) the generated block of bindings/python/granula.py.

    gen_ctypes.py granula.h granula.py          rewrite the block in place
    gen_ctypes.py --check granula.h granula.py  exit 1 if it is out of date

The block between the '# ---- generated: begin' and '# ---- generated: end'
lines holds the constants of granula.h (without the GRANULA_ prefix), the
number of doubles per particle / grid field and measure (read from the
comment after each #define: '/* 3 per particle */', '/* (1) ... */'), and
the prototype of every GRANULA_API function as type tokens that granula.py
turns into ctypes argtypes.  The header parser is the Fortran generator's
(bindings/fortran/gen_f03.py), so both bindings read granula.h the same way.
"""
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fortran"))
import gen_f03  # noqa: E402

BEGIN = "# ---- generated: begin"
END = "# ---- generated: end"

SCALAR_TOKENS = {"int": "int", "double": "double", "int64_t": "int64", "size_t": "size"}


def token(h, fn, p):
    if p.base in h.handles:
        return {1: "h", 2: "hp"}[p.ptr]
    if p.base in h.callbacks and p.ptr == 0:
        return "fn"
    if p.base == "void" and p.ptr == 1:
        return "vp"
    if p.base == "char" and p.ptr == 1:
        return "s" if p.const else "buf"
    if p.base in SCALAR_TOKENS:
        t = SCALAR_TOKENS[p.base]
        return t if p.ptr == 0 else t + "*"
    raise ValueError("%s: no ctypes mapping for '%s'" % (fn.name, p.text))


def ret_token(fn):
    r = re.sub(r"\s+", " ", fn.ret.strip())
    if r == "void":
        return "void"
    if r in SCALAR_TOKENS:
        return SCALAR_TOKENS[r]
    if r == "const char *":
        return "s"
    if re.match(r"^granula_\w+ \*$", r):  # a borrowed handle (granula_particles_context)
        return "h"
    raise ValueError("%s: no ctypes mapping for return type '%s'" % (fn.name, fn.ret))


def components(header_path, prefix):
    """{short name: doubles per item} from '#define GRANULA_P_X n /* k ...' lines."""
    out = {}
    with open(header_path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"#define GRANULA_(%s\w+)\s+\d+\s*/\*\s*\(?(\d+)\)?" % prefix, line)
            if m:
                out[m.group(1)] = int(m.group(2))
    return out


def block(header_path):
    h = gen_f03.parse_header(header_path)
    o = [BEGIN + " (bindings/python/gen_ctypes.py from granula.h; do not edit) ----"]
    o.append("# status codes")
    for name, val, _text in h.statuses:
        o.append("%s = %d" % (name[len("GRANULA_"):], val))
    o.append("STATUS_NAMES = {%s}" % ", ".join("%d: %r" % (v, n) for n, v, _t in h.statuses))
    o.append("# #define GRANULA_* constants")
    for name, kind, val in h.defines:
        o.append("%s = %r" % (name[len("GRANULA_"):], val))
    for var, prefix in (("PARTICLE_FIELD", "P_"), ("PARTICLE_MEASURE", "M_"), ("GRID_FIELD", "G_"),
                        ("GRID_MEASURE", "GM_"), ("COUPLER_DIAG", "CDIAG_")):
        comps = components(header_path, prefix)
        o.append("%s_COMPONENTS = {%s}" % (var, ", ".join("%s: %d" % (k, v) for k, v in comps.items())))
    o.append("_PROTOTYPES = {")
    for fn in h.functions:
        toks = [token(h, fn, p) for p in fn.params]
        o.append("    %r: (%r, (%s)),"
                 % (fn.name, ret_token(fn), "".join("%r, " % t for t in toks)))
    o.append("}")
    o.append(END + " ----")
    return "\n".join(o) + "\n"


def splice(text, new_block):
    b = text.index(BEGIN)
    e = text.index(END)
    e = text.index("\n", e) + 1
    return text[:b] + new_block + text[e:]


def main(argv):
    check = "--check" in argv
    args = [a for a in argv[1:] if a != "--check"]
    if len(args) != 2:
        sys.stderr.write(__doc__)
        return 2
    header, module = args
    with open(module, encoding="utf-8") as f:
        text = f.read()
    new = splice(text, block(header))
    if check:
        if new != text:
            sys.stderr.write("%s is out of date with %s: run bindings/python/gen_ctypes.py %s %s\n"
                             % (module, header, header, module))
            return 1
        print("%s: generated block up to date with %s" % (module, header))
        return 0
    if new != text:
        with open(module, "w", encoding="utf-8") as f:
            f.write(new)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
