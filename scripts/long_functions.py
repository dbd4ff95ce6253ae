#!/usr/bin/python3
"""Lists functions in src/ longer than a limit (default 150 lines).

A function is a definition whose opening line ends with '{' at brace depth 0
of a namespace (or one level inside a class body) and that is not a
namespace, class, struct, enum or union. Lambdas are counted with their
enclosing function. Usage: long_functions.py [LIMIT] [DIR...]
"""
import os
import re
import sys

NOT_FUNC = re.compile(r"^\s*(namespace|class|struct|enum|union|extern)\b|^\s*(template\s*<[^>]*>\s*)?(class|struct)\b")


def strip(line):
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])*'", "''", line)
    return line.split("//")[0]


def scan(path, limit):
    out = []
    lines = open(path, errors="replace").read().split("\n")
    depth = 0
    scopes = []  # stack of (kind, start_line, depth_at_open)
    in_comment = False
    for i, raw in enumerate(lines):
        line = raw
        if in_comment:
            if "*/" not in line:
                continue
            line = line.split("*/", 1)[1]
            in_comment = False
        if "/*" in line and "*/" not in line.split("/*", 1)[1]:
            line = line.split("/*", 1)[0]
            in_comment = True
        line = strip(line)
        for ch in line:
            if ch == "{":
                non_func_scopes = all(k != "func" for k, _, _ in scopes)
                kind = "block"
                if non_func_scopes:
                    head = line.strip()
                    # the statement that opens this brace: this line, or the previous one(s)
                    j, text = i, head
                    while j > 0 and not re.search(r"[)\w>]\s*(const|noexcept|override|final|->[^{]*)?\s*(:.*)?\{", text) and len(text) < 400:
                        j -= 1
                        text = strip(lines[j]).strip() + " " + text
                    if NOT_FUNC.search(text) or "=" in text.split("(")[0]:
                        kind = "type"
                    elif "(" in text:
                        kind = "func"
                    else:
                        kind = "type"
                scopes.append((kind, i, depth))
                depth += 1
            elif ch == "}":
                depth -= 1
                if scopes:
                    kind, start, _ = scopes.pop()
                    n = i - start + 1
                    if kind == "func" and n > limit:
                        out.append((n, path, start + 1, strip(lines[start]).strip()[:80]))
    return out


def main():
    args = sys.argv[1:]
    limit = int(args.pop(0)) if args and args[0].isdigit() else 150
    dirs = args or ["src"]
    found = []
    for d in dirs:
        for root, _, files in os.walk(d):
            for f in files:
                if f.endswith((".cpp", ".hpp", ".h")):
                    found += scan(os.path.join(root, f), limit)
    for n, p, l, text in sorted(found, reverse=True):
        print("%4d lines  %s:%d  %s" % (n, p, l, text))
    print("%d functions longer than %d lines" % (len(found), limit))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
