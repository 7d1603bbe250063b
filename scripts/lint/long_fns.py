#!/usr/bin/env python3
"""List Rust functions longer than a limit (default 120 lines), outside test modules.

    python3 scripts/lint/long_fns.py [--max 120] [src]

Exit 1 when any is found (CI runs it). A function is counted from its `fn` line to its
closing brace; `#[cfg(test)]` modules and files named tests.rs are skipped.
"""
import os, re, sys

def functions(text):
    lines = text.split("\n")
    i, n = 0, len(lines)
    skip_depth = None
    depth = 0
    out = []
    pending_test = False
    stack = []  # (kind, name, start_line, depth_at_open)
    for ln, line in enumerate(lines, 1):
        code = re.sub(r'//.*', '', line)
        code = re.sub(r'"(\\.|[^"\\])*"', '""', code)
        code = re.sub(r"'(\\.|[^'\\])'", "''", code)
        if re.search(r'#\[cfg\(test\)\]', code):
            pending_test = True
        m = re.search(r'\bfn\s+([A-Za-z_][A-Za-z0-9_]*)', code)
        if m and skip_depth is None:
            stack.append(("fn", m.group(1), ln, depth, False))
        if pending_test and re.search(r'\bmod\s+\w+', code):
            if skip_depth is None:
                skip_depth = depth
            pending_test = False
        for ch in code:
            if ch == '{':
                depth += 1
                if stack and stack[-1][4] is False and stack[-1][3] == depth - 1:
                    k = stack[-1]
                    stack[-1] = (k[0], k[1], k[2], k[3], True)
            elif ch == '}':
                depth -= 1
                if stack and stack[-1][4] and depth == stack[-1][3]:
                    k = stack.pop()
                    out.append((k[1], k[2], ln))
                if skip_depth is not None and depth == skip_depth:
                    skip_depth = None
            elif ch == ';':
                # a declaration without a body (trait method)
                if stack and stack[-1][4] is False and depth == stack[-1][3]:
                    stack.pop()
    return out

def main():
    args = sys.argv[1:]
    limit = 120
    if args[:1] == ["--max"]:
        limit = int(args[1]); args = args[2:]
    root = args[0] if args else "src"
    bad = []
    for d, _, files in os.walk(root):
        for f in sorted(files):
            if not f.endswith(".rs") or f == "tests.rs":
                continue
            p = os.path.join(d, f)
            for name, a, b in functions(open(p, encoding="utf-8").read()):
                if b - a + 1 > limit:
                    bad.append((b - a + 1, p, a, name))
    for length, p, a, name in sorted(bad, reverse=True):
        print(f"{p}:{a}: fn {name} is {length} lines (limit {limit})")
    sys.exit(1 if bad else 0)

main()
