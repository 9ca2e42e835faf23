#!/usr/bin/env python3
"""Generate the Fortran 2018 bind(C) module of granula from granula.h.

    gen_f03.py granula.h > granula_c.f90

In the manner of FFTW's f03api.sh: nothing in the module is written by hand,
so the constants and interfaces cannot drift from the C header.

What is generated
  * the status codes of the GRANULA_STATUS_LIST X-macro table, and every
    object-like  #define GRANULA_NAME value  whose value is an integer
    expression, a floating literal or a string literal, as integer(c_int) /
    real(c_double) / character parameters (anything else is reported);
    A constant whose name equals a function's name once case is folded
    (Fortran is case-insensitive: GRANULA_VERSION_NUMBER vs
    granula_version_number) is renamed GRANULA_HEADER_...;
  * an interface for every GRANULA_API function;
  * a module procedure for every function-like macro granula_x(args) that
    expands to a call of a GRANULA_API function (granula_ctx_create, which
    passes the header's version).

Type mapping (C -> Fortran dummy)
  int, double, int64_t, size_t      integer(c_int) / real(c_double) /
                                    integer(c_int64_t) / integer(c_size_t), value
  handle *  (typedef struct X X)    type(c_ptr), value
  handle ** (constructors)          type(c_ptr), intent(out)
  void *                            type(c_ptr), value
  callback typedef (granula_*_fn)   type(c_funptr), value
  const char *                      character(kind=c_char), intent(in) :: s(*)
                                    (null-terminated: pass trim(s)//c_null_char;
                                    never a hidden length argument)
  char *                            character(kind=c_char), intent(out) :: s(*)
  T *p, T p[N]                      T, intent(in|out), optional :: p(*) when p is
                                    an array, T, intent(out), optional :: p when
                                    it is a single output value
  A data pointer is `optional` in Fortran: an absent argument passes NULL
  (Fortran 2018, 18.3.6), which the C function accepts where its comment says
  "may be NULL" and refuses with GRANULA_E_INVALID elsewhere.

Array or scalar?  A pointer parameter is an array if it is declared with [N],
or is const, or is named one of ARRAY_NAMES, or the function also takes a
count-like value parameter (COUNT_NAMES).  Otherwise it is one output value
(int *mat, int64_t *n, double *dt).

The parser (parse_header) is also used by bindings/python/gen_ctypes.py.
"""
import re
import sys

ARRAY_NAMES = {"out", "in", "data", "buf", "ids", "ids_out", "values"}
COUNT_NAMES = {"n", "count", "bufsize", "nvalues"}

SCALARS = {
    "int": ("integer(c_int)", "c_int"),
    "double": ("real(c_double)", "c_double"),
    "int64_t": ("integer(c_int64_t)", "c_int64_t"),
    "size_t": ("integer(c_size_t)", "c_size_t"),
}


class Param:
    """One C parameter: base type, pointer depth, const, array length, name."""

    def __init__(self, text):
        self.text = text.strip()
        m = re.match(r"^(.*?)([A-Za-z_]\w*)\s*(\[\s*(\w*)\s*\])?$", self.text)
        if not m:
            raise ValueError("cannot parse parameter %r" % text)
        decl, self.name, arr, alen = m.group(1), m.group(2), m.group(3), m.group(4)
        self.const = bool(re.search(r"\bconst\b", decl))
        self.ptr = decl.count("*") + (1 if arr else 0)
        self.array_len = alen if arr else None
        self.base = re.sub(r"\bconst\b|\*", " ", decl).split()
        self.base = " ".join(self.base)


class Function:
    def __init__(self, ret, name, params):
        self.ret = ret
        self.name = name
        self.params = params


class Header:
    def __init__(self):
        self.statuses = []   # (name, value, text)
        self.defines = []    # (name, kind, value)  kind: int|str
        self.handles = set()
        self.callbacks = set()
        self.functions = []
        self.macros = []     # (name, args, target, call_args)
        self.skipped = []    # (name, value) of #defines that are not constants


def strip_comments(src):
    src = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), src, flags=re.S)
    src = re.sub(r"//[^\n]*", "", src)
    return src


def logical_lines(src):
    return src.replace("\\\n", " ").split("\n")


def eval_int(expr, known):
    """Evaluate an integer constant expression of literals and known names."""
    toks = re.findall(r"[A-Za-z_]\w*|\d+|[()+\-*/]|\S", expr)
    out = []
    for t in toks:
        if re.fullmatch(r"\d+", t) or t in "()+-*/":
            out.append("//" if t == "/" else t)
        elif t in known:
            out.append(str(known[t]))
        else:
            return None
    try:
        return int(eval(" ".join(out), {"__builtins__": {}}, {}))
    except Exception:  # noqa: BLE001 -- anything not a plain integer is skipped
        return None


def parse_header(path):
    with open(path, encoding="utf-8") as f:
        raw = f.read()
    src = strip_comments(raw)
    h = Header()
    known = {}
    for line in logical_lines(src):
        line = line.strip()
        m = re.match(r"#\s*define\s+GRANULA_STATUS_LIST\(X\)\s*(.*)$", line)
        if m:
            for name, val, text in re.findall(r'X\(\s*(\w+)\s*,\s*(-?\d+)\s*,\s*"((?:[^"\\]|\\.)*)"\s*\)',
                                              m.group(1)):
                h.statuses.append((name, int(val), text))
                known[name] = int(val)
            continue
        m = re.match(r"#\s*define\s+(GRANULA_\w+)(\(?)\s*(.*)$", line)
        if m:
            name, fnlike, val = m.group(1), m.group(2), m.group(3).strip()
            if fnlike or "__" in name or name.endswith("_") or name in ("GRANULA_H", "GRANULA_API"):
                continue
            sm = re.fullmatch(r'"((?:[^"\\]|\\.)*)"', val)
            if sm:
                h.defines.append((name, "str", sm.group(1)))
                continue
            iv = eval_int(val, known)
            if iv is not None:
                known[name] = iv
                h.defines.append((name, "int", iv))
                continue
            fm = re.fullmatch(r"\(?\s*([-+]?(\d+\.\d*|\.\d+|\d+)([eE][-+]?\d+)?)\s*\)?", val)
            if fm:
                h.defines.append((name, "real", float(fm.group(1))))
                continue
            h.skipped.append((name, val))
            continue
        m = re.match(r"#\s*define\s+(granula_\w+)\(([^)]*)\)\s+(granula_\w+)\((.*)\)\s*$", line)
        if m:
            args = [a.strip() for a in m.group(2).split(",")]
            call = [a.strip() for a in split_args(m.group(4))]
            h.macros.append((m.group(1), args, m.group(3), call))
    flat = re.sub(r"\s+", " ", "\n".join(l for l in logical_lines(src) if not l.strip().startswith("#")))
    for name, name2 in re.findall(r"typedef struct (granula_\w+) (granula_\w+)\s*;", flat):
        if name == name2:
            h.handles.add(name)
    for name in re.findall(r"typedef [^;()]*\(\s*\*\s*(granula_\w+)\s*\)\s*\(", flat):
        h.callbacks.add(name)
    for ret, name, params in re.findall(r"GRANULA_API ([^;()]*?)\b(granula_\w+)\s*\(([^()]*)\)\s*;", flat):
        ps = [] if params.strip() in ("", "void") else [Param(p) for p in params.split(",")]
        h.functions.append(Function(ret.strip(), name, ps))
    # every GRANULA_API declaration must have been understood (a parameter
    # list with parentheses, e.g. an inline function-pointer type, would not be)
    decls = re.findall(r"GRANULA_API [^;]*;", flat)
    if len(decls) != len(h.functions):
        parsed = {f.name for f in h.functions}
        bad = [d for d in decls if not any(re.search(r"\b%s\s*\(" % n, d) for n in parsed)]
        raise ValueError("cannot parse these declarations (use a typedef for callbacks): %s" % bad)
    return h


def split_args(s):
    out, depth, cur = [], 0, ""
    for ch in s:
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
            continue
        depth += ch == "("
        depth -= ch == ")"
        cur += ch
    out.append(cur)
    return out


def is_array(fn, p):
    if p.array_len is not None or p.const or p.name in ARRAY_NAMES:
        return True
    return any(q.ptr == 0 and q.name in COUNT_NAMES and q.base in ("size_t", "int64_t", "int") for q in fn.params)


def fortran_dummy(h, fn, p):
    """Declaration line of the Fortran dummy for parameter p."""
    if p.base in h.handles:
        if p.ptr == 1:
            return "type(c_ptr), value :: " + p.name
        if p.ptr == 2:
            return "type(c_ptr), intent(out) :: " + p.name
    if p.base in h.callbacks and p.ptr == 0:
        return "type(c_funptr), value :: " + p.name
    if p.base == "void" and p.ptr == 1:
        return "type(c_ptr), value :: " + p.name
    if p.base == "char" and p.ptr == 1:
        return "character(kind=c_char), intent(%s) :: %s(*)" % ("in" if p.const else "out", p.name)
    if p.base in SCALARS:
        ftype = SCALARS[p.base][0]
        if p.ptr == 0:
            return "%s, value :: %s" % (ftype, p.name)
        if p.ptr == 1:
            intent = "in" if p.const else "out"
            shape = "(*)" if is_array(fn, p) else ""
            return "%s, intent(%s), optional :: %s%s" % (ftype, intent, p.name, shape)
    raise ValueError("%s: no Fortran mapping for parameter '%s'" % (fn.name, p.text))


def fortran_result(h, fn):
    r = re.sub(r"\s+", " ", fn.ret.strip())
    if r == "void":
        return None
    if r in SCALARS:
        return SCALARS[r][0]
    if r in ("const char *", "char *") or r.endswith("*"):
        return "type(c_ptr)"
    raise ValueError("%s: no Fortran mapping for return type '%s'" % (fn.name, fn.ret))


def wrap(line, indent):
    """Break a free-form line at commas so that it stays under 100 columns."""
    if len(line) <= 100:
        return [line]
    parts, cur = [], line
    while len(cur) > 100:
        cut = cur.rfind(", ", 0, 96)
        if cut < 0:
            break
        parts.append(cur[: cut + 1] + " &")
        cur = " " * (indent + 4) + cur[cut + 2:]
    parts.append(cur)
    return parts


def rename_map(h):
    fnames = {f.name.lower() for f in h.functions} | {m[0].lower() for m in h.macros}
    ren = {}
    for name, _v, _t in h.statuses:
        if name.lower() in fnames:
            ren[name] = name.replace("GRANULA_", "GRANULA_HEADER_", 1)
    for name, _k, _v in h.defines:
        if name.lower() in fnames:
            ren[name] = name.replace("GRANULA_", "GRANULA_HEADER_", 1)
    return ren


def generate(h, src_name="granula.h"):
    ren = rename_map(h)
    o = []
    o.append("! granula_c -- Fortran 2018 bind(C) interface to granula.")
    o.append("! GENERATED by bindings/fortran/gen_f03.py from %s: do not edit." % src_name)
    o.append("! Strings passed in must be null-terminated (trim(s)//c_null_char); there")
    o.append("! are no hidden length arguments.  Absent optional arguments pass NULL.")
    o.append("module granula_c")
    o.append("  use, intrinsic :: iso_c_binding")
    o.append("  implicit none")
    o.append("")
    o.append("  ! status codes (GRANULA_STATUS_LIST)")
    for name, val, text in h.statuses:
        o.append("  integer(c_int), parameter :: %s = %d  ! %s" % (ren.get(name, name), val, text))
    o.append("")
    o.append("  ! #define GRANULA_* constants")
    for name, kind, val in h.defines:
        nm = ren.get(name, name)
        if kind == "int":
            o.append("  integer(c_int), parameter :: %s = %d" % (nm, val))
        elif kind == "real":
            o.append("  real(c_double), parameter :: %s = %s_c_double" % (nm, repr(val).upper()))
        else:
            o.append('  character(len=*), parameter :: %s = "%s"' % (nm, val.replace('"', '""')))
    o.append("")
    o.append("  interface")
    for fn in h.functions:
        names = [p.name for p in fn.params]
        res = fortran_result(h, fn)
        kw = "function" if res else "subroutine"
        head = "    %s %s(%s) bind(C, name=\"%s\")" % (kw, fn.name, ", ".join(names), fn.name)
        if res:
            head += " result(granula_result_)"
        o.extend(wrap(head, 4))
        o.append("      import")
        o.append("      implicit none")
        for p in fn.params:
            o.append("      " + fortran_dummy(h, fn, p))
        if res:
            o.append("      %s :: granula_result_" % res)
        o.append("    end %s %s" % (kw, fn.name))
    o.append("  end interface")
    o.append("")
    o.append("contains")
    byname = {f.name: f for f in h.functions}
    for name, args, target, call in h.macros:
        tf = byname.get(target)
        if tf is None or len(call) != len(tf.params):
            raise ValueError("macro %s: cannot map onto %s" % (name, target))
        decls, actual = {}, []
        for c, tp in zip(call, tf.params):
            c = c.strip()
            m = re.fullmatch(r"\(?\s*(\w+)\s*\)?", c)
            if m and m.group(1) in args:
                decls[m.group(1)] = fortran_dummy(h, tf, Param(tp.text.replace(tp.name, m.group(1))))
                actual.append(m.group(1))
            elif c in ren or re.fullmatch(r"GRANULA_\w+", c):
                actual.append(ren.get(c, c))
            else:
                raise ValueError("macro %s: argument %r not mappable" % (name, c))
        res = fortran_result(h, tf)
        o.append("")
        o.append("  ! the macro %s(%s) of granula.h" % (name, ", ".join(args)))
        o.extend(wrap("  function %s(%s) result(granula_result_)" % (name, ", ".join(args)), 2))
        for a in args:
            o.append("    " + decls[a])
        o.append("    %s :: granula_result_" % res)
        o.extend(wrap("    granula_result_ = %s(%s)" % (target, ", ".join(actual)), 4))
        o.append("  end function %s" % name)
    o.append("end module granula_c")
    return "\n".join(o) + "\n"


def main(argv):
    if len(argv) < 2:
        sys.stderr.write("usage: gen_f03.py granula.h [out.f90]\n")
        return 2
    h = parse_header(argv[1])
    if not h.statuses or not h.functions:
        sys.stderr.write("gen_f03.py: no statuses or functions found in %s\n" % argv[1])
        return 1
    for name, val in h.skipped:
        sys.stderr.write("gen_f03.py: note: #define %s %s is not a constant; skipped\n" % (name, val))
    text = generate(h)
    if len(argv) > 2:
        with open(argv[2], "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
