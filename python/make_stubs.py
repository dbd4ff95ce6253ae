#!/usr/bin/python3
"""Writes the type stubs (.pyi) of the metrobot extension from the built
module's own signatures (pybind11 puts them on the first line of every
docstring), so that editors complete names and types.

  PYTHONPATH=build/python /usr/bin/python3 python/make_stubs.py python/metrobot
  (--check: compare with the files there instead, exit 1 when they differ)

Output: _metrobot.pyi (the top level) and one <submodule>.pyi per submodule.
"""
import argparse
import enum
import inspect
import pathlib
import re
import sys

HEADER = '"""Type stubs of metrobot.{name} (written by python/make_stubs.py from the built module)."""\n\n'
IMPORTS = "from typing import Any, Dict, List, Tuple, overload\n\nimport numpy\n"


def clean(text):
    """A pybind11 signature made valid Python: NumPy shapes and object defaults dropped, own names short."""
    text = re.sub(r"numpy\.ndarray\[[^\]]*\](\])?", "numpy.ndarray", text)
    text = re.sub(r"numpy\.ndarray\]", "numpy.ndarray", text)
    text = re.sub(r"=\s*<[^>]*>", "= ...", text)
    text = re.sub(r"=\s*array\([^)]*\)", "= ...", text)
    text = re.sub(r"metrobot\._metrobot\.(\w+\.)*", "", text)
    text = text.replace("os.PathLike", "Any")
    return text


def signature(name, doc):
    first = (doc or "").strip().splitlines()[0] if doc else ""
    if first.startswith(name + "("):
        return clean(first)
    return f"{name}(*args, **kwargs) -> Any"


def summary(doc, indent):
    lines = [l.strip().replace('"""', "'") for l in (doc or "").strip().splitlines()[1:] if l.strip()]
    return f"\n{indent}    ".join(lines)


def emit_function(name, obj, indent, static=False):
    out = []
    doc = obj.__doc__ or ""
    sigs = [l for l in doc.splitlines() if l.startswith(name + "(") or re.match(r"\d+\. " + name + r"\(", l)]
    sigs = [re.sub(r"^\d+\. ", "", s) for s in sigs] or [signature(name, doc)]
    for s in sigs:
        if len(sigs) > 1:
            out.append(f"{indent}@overload")
        if static:
            out.append(f"{indent}@staticmethod")
            s = re.sub(r"^(\w+)\(", r"\1(", s)
        line = f"{indent}def {clean(s)}:"
        text = summary(doc, indent)
        out.append(f'{line}\n{indent}    """{text}"""' if text and len(sigs) == 1 else f"{line} ...")
    return out


def emit_class(name, cls):
    bases = "enum.Enum" if hasattr(cls, "__members__") else ("ValueError" if issubclass(cls, ValueError) else "")
    out = [f"class {name}({bases}):" if bases else f"class {name}:"]
    if cls.__doc__ and not hasattr(cls, "__members__"):
        text = "\n    ".join(l.strip().replace('"""', "'") for l in cls.__doc__.strip().splitlines())
        out.append(f'    """{text}"""')
    if hasattr(cls, "__members__"):
        for m in cls.__members__:
            out.append(f"    {m} = ...")
        return out
    if issubclass(cls, ValueError):
        for a in ("file", "line", "field", "value", "message"):
            out.append(f"    {a}: {'int' if a == 'line' else 'str'}")
        return out
    for n, v in sorted(vars(cls).items()):
        if n.startswith("_") and n not in ("__init__",):
            continue
        if isinstance(v, property):
            doc = (v.fget.__doc__ or "") if v.fget else ""
            m = re.search(r"->\s*(.+)$", (doc.strip().splitlines() or [""])[0])
            kind = clean(m.group(1)) if m else "Any"
            out.append(f"    {n}: {kind}")
        elif isinstance(v, staticmethod) or type(v).__name__ == "builtin_function_or_method":
            out += emit_function(n, getattr(cls, n), "    ", static=True)
        elif callable(v) and n != "__init__":
            out += emit_function(n, v, "    ")
    if inspect.isfunction(vars(cls).get("__init__")):  # the options classes: keyword construction (__init__.py)
        out.append("    def __init__(self, **fields: Any) -> None: ...")
    return out


def stub(module, name):
    lines = [HEADER.format(name=name) + ("import enum\n" + IMPORTS)]
    subs = []
    for n, v in sorted(vars(module).items()):
        if n.startswith("_"):
            continue
        if inspect.ismodule(v):
            subs.append(n)
            continue
        if inspect.isclass(v):
            lines.append("\n".join(emit_class(n, v)) + "\n")
        elif callable(v):
            lines.append("\n".join(emit_function(n, v, "")) + "\n")
    for s in subs:
        lines.append(f"from . import {s} as {s}\n")
    return "\n".join(lines), subs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    here = pathlib.Path(__file__).resolve().parent  # python/ holds the sources, not the built module
    sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != here]
    import metrobot._metrobot as top

    files = {}
    text, subs = stub(top, "_metrobot")
    files["_metrobot.pyi"] = text
    for s in subs:
        files[f"{s}.pyi"] = stub(getattr(top, s), s)[0]
    folder = pathlib.Path(a.folder)
    stale = [f for f, t in files.items() if not (folder / f).exists() or (folder / f).read_text() != t]
    if a.check:
        if stale:
            print(f"stale stubs: {', '.join(stale)} (run python/make_stubs.py)", file=sys.stderr)
            return 1
        print(f"stubs current: {', '.join(sorted(files))}")
        return 0
    for f, t in files.items():
        (folder / f).write_text(t)
    print(f"wrote {', '.join(sorted(files))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
