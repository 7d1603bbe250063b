#!/usr/bin/env python3
"""Report import circles between the library's files (modules), outside test code.

    python3 scripts/lint/import_cycles.py [src]

Each file is a module (`a/b.rs` and `a/b/mod.rs` are `a::b`). An edge A → B is a path
`crate::…` (or `super::…`) in A's non-test code that resolves to module B or an item in
it. Re-exports (`pub use`) and `mod` declarations in a parent are not edges. Strongly
connected groups of more than one module are printed; exit 1 when there are any.
"""
import os, re, sys

def module_of(path, root):
    rel = os.path.relpath(path, root)[:-3].split(os.sep)
    if rel[-1] == "mod" or rel == ["lib"] or rel == ["main"]:
        rel = rel[:-1]
    return tuple(rel)

def strip_tests(text):
    out, skip, depth, pending = [], None, 0, False
    for line in text.split("\n"):
        code = re.sub(r'//.*', '', line)
        code = re.sub(r'"(\\.|[^"\\])*"', '""', code)
        if "#[cfg(test)]" in code:
            pending = True
            continue
        if pending and re.match(r'\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*;', code):
            pending = False
            continue
        if pending and re.search(r'\bmod\s+\w+\s*\{', code) and skip is None:
            skip = depth
            pending = False
        elif pending and code.strip() and not code.strip().startswith("#"):
            pending = False
        for ch in code:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if skip is not None and depth == skip:
                    skip = None
                    code = ""
        if skip is None:
            out.append(code)
    return "\n".join(out)

def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "src"
    files = {}
    for d, _, fs in os.walk(root):
        for f in fs:
            if f.endswith(".rs"):
                p = os.path.join(d, f)
                if os.path.relpath(p, root) == "main.rs" or os.path.relpath(p, root).startswith("cmd"):
                    continue  # the binary crate
                files[module_of(p, root)] = p
    mods = set(files)
    def resolve(parts):
        for n in range(len(parts), 0, -1):
            if tuple(parts[:n]) in mods:
                return tuple(parts[:n])
        return None
    edges = {m: set() for m in mods}
    for m, p in files.items():
        text = strip_tests(open(p, encoding="utf-8").read())
        # expand `use crate::a::{b, c::d}` one level of braces
        for stmt in re.findall(r'(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);', text):
            if stmt[0]:
                continue  # re-export
            body = re.sub(r'\s+', '', stmt[1])
            paths = []
            mm = re.match(r'(crate|super|self)((?:::\w+)*)::\{(.*)\}$', body)
            if mm:
                base = mm.group(1) + mm.group(2)
                depth, cur, items = 0, "", []
                for ch in mm.group(3):
                    if ch == "{": depth += 1
                    if ch == "}": depth -= 1
                    if ch == "," and depth == 0:
                        items.append(cur); cur = ""
                    else:
                        cur += ch
                items.append(cur)
                paths = [base + "::" + it.split("::{")[0] for it in items if it]
            else:
                paths = [body]
            for path in paths:
                add_edge(edges, m, path, resolve, p)
        for path in re.findall(r'\b((?:crate|super)(?:::\w+)+)', re.sub(r'(pub(?:\([^)]*\))?\s+)?use\s+[^;]+;', '', text)):
            add_edge(edges, m, path, resolve, p)
    cycles = sccs(edges)
    for c in cycles:
        print("import circle: " + " <-> ".join("::".join(x) or "crate" for x in sorted(c)))
    sys.exit(1 if cycles else 0)

def add_edge(edges, m, path, resolve, p):
    parts = path.split("::")
    if parts[0] == "crate":
        parts = parts[1:]
    elif parts[0] in ("super", "self"):
        base = list(m) if p.endswith("mod.rs") else list(m)
        # in a.rs (module a), `super` is a's parent; in a/mod.rs too
        while parts and parts[0] in ("super", "self"):
            if parts[0] == "super":
                base = base[:-1]
            parts = parts[1:]
        parts = base + parts
    else:
        return
    target = resolve(parts)
    if target is None or target == m:
        return
    # a parent naming its own child module (declaring/using it) is the tree, not a circle
    # when the child does not use the parent back; count it as an edge all the same.
    edges[m].add(target)

def sccs(edges):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    sys.setrecursionlimit(10000)
    def visit(v):
        index[v] = low[v] = counter[0]; counter[0] += 1
        stack.append(v); on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w); low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop(); on.discard(w); comp.append(w)
                if w == v: break
            if len(comp) > 1:
                out.append(comp)
    for v in list(edges):
        if v not in index:
            visit(v)
    return out

main()
