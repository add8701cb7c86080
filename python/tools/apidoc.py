#!/usr/bin/env python3
"""Writes the API reference of docs/python.md from the package's docstrings (between the
markers <!-- api:begin --> and <!-- api:end -->).

    PYTHONPATH=build/python python3 python/tools/apidoc.py           rewrite docs/python.md
    PYTHONPATH=build/python python3 python/tools/apidoc.py --check   exit 1 if it is stale
"""
import inspect
import os
import sys

import mbd

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOC = os.path.join(ROOT, "docs", "python.md")
BEGIN, END = "<!-- api:begin -->", "<!-- api:end -->"


def clean(doc):
    return inspect.cleandoc(doc or "").strip()


def signature(name, obj, doc):
    """the first docstring line when it is the signature (C methods), else inspect's"""
    first = doc.split("\n", 1)[0]
    if first.startswith(name.split(".")[-1] + "("):
        return first, doc.split("\n", 1)[1].strip() if "\n" in doc else ""
    try:
        return name.split(".")[-1] + str(inspect.signature(obj)), doc
    except (TypeError, ValueError):
        return name.split(".")[-1], doc


def block(title, doc):
    out = ["#### `%s`" % title, ""]
    if doc:
        out += ["```text", doc, "```", ""]
    return out


def members(cls):
    seen = []
    for name in sorted(dir(cls)):
        if name.startswith("_"):
            continue
        attr = inspect.getattr_static(cls, name)
        seen.append((name, attr, getattr(cls, name)))
    return seen


def describe_class(cls, qualname):
    lines = ["### %s" % qualname, "", "```text", clean(cls.__doc__), "```", ""]
    props, methods = [], []
    for name, static, value in members(cls):
        if isinstance(static, (property,)) or type(static).__name__ == "getset_descriptor":
            props.append((name, clean(static.__doc__)))
        elif callable(value):
            doc = clean(value.__doc__)
            sig, rest = signature(name, value, doc)
            methods.append((sig, rest))
    if props:
        lines += ["Properties:", ""]
        lines += ["- `%s`: %s" % (n, d.replace("\n", " ")) for n, d in props]
        lines.append("")
    for sig, rest in methods:
        lines += block("%s.%s" % (qualname.split(".")[-1], sig), rest)
    return lines


def reference():
    lines = [BEGIN, "", "*Generated from the docstrings by python/tools/apidoc.py.*", ""]
    for cls in (mbd.Model, mbd.Body, mbd.Load, mbd.Simulation, mbd.Constraints):
        lines += describe_class(cls, "mbd." + cls.__name__)
    lines += ["### Errors and warnings", ""]
    for cls in (mbd.Error, mbd.MbdWarning, mbd.StopSimulation):
        lines += ["#### `mbd.%s`" % cls.__name__, "", "```text", clean(cls.__doc__), "```", ""]
    lines += ["### Functions", ""]
    for name in ("loads", "load_urdf", "load_urdf_string", "rotation_from_tait_bryan",
                 "rotation_from_rpy", "tait_bryan_from_rotation", "rotation_from_quaternion",
                 "quaternion_from_rotation", "tait_bryan_rate_matrix", "tait_bryan_rates",
                 "floating_to_free", "free_to_floating", "status_name"):
        fn = getattr(mbd, name)
        sig, rest = signature(name, fn, clean(fn.__doc__))
        lines += block("mbd." + sig, rest)
    lines += ["### Constants", "",
              "- `mbd.WORLD` (-1): the parent of a root body, the world in loop closures",
              "- `mbd.Joint`: FIXED, REVOLUTE, PRISMATIC, HELICAL, SPHERICAL, FLOATING, FREE",
              "- `mbd.LOOP_RX, LOOP_RY, LOOP_RZ, LOOP_TX, LOOP_TY, LOOP_TZ, LOOP_POINT, "
              "LOOP_WELD`: loop-closure rows",
              "- `mbd.load_dtype`: the numpy dtype laid out as `mbd_load`: %s"
              % ", ".join("%s %s" % (n, mbd.load_dtype.fields[n][0].str
                                     if mbd.load_dtype.fields[n][0].shape == ()
                                     else "(3,) float64") for n in mbd.load_dtype.names),
              "", END]
    return "\n".join(lines)


def main():
    with open(DOC) as f:
        text = f.read()
    a, b = text.index(BEGIN), text.index(END) + len(END)
    new = text[:a] + reference() + text[b:]
    if "--check" in sys.argv:
        if new != text:
            print("docs/python.md: the API reference is not the docstrings' (run %s)"
                  % os.path.relpath(__file__, ROOT))
            return 1
        return 0
    with open(DOC, "w") as f:
        f.write(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
