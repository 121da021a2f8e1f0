#!/usr/bin/env python3
"""Checks the layering of README's "Architecture": no two source files import each other
(directly or around a longer cycle), `crate::cli` is named only under src/cli/, and no file
is over 800 lines apart from the SIMD kernels of solvers/ (hermite/x4.rs).
An import is a `use` or a path through `crate::`, `super::` or a module declared by the file
(`mod x;` itself is not one). Exits 1 and says what breaks a rule."""
import os, re, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRATES = {"crate": os.path.join(ROOT, "src"), "solvers": os.path.join(ROOT, "solvers", "src")}
MAX_LINES = 800
EXEMPT = {"solvers/src/hermite/x4.rs"}

def module_of(path, base):
    rel = os.path.relpath(path, base)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return rel

def file_of(mod, base):
    """The file that defines module path `mod`, or of its longest prefix that is a file."""
    for k in range(len(mod), -1, -1):
        p = mod[:k]
        cands = [os.path.join(base, *p) + ".rs", os.path.join(base, *p, "mod.rs")] if p else [os.path.join(base, "lib.rs")]
        for c in cands:
            if os.path.isfile(c):
                return c
    return None

def imports(path, base):
    text = open(path).read()
    text = re.sub(r"//[^\n]*", "", text)
    # Test modules may import what they test.
    text = re.split(r"#\[cfg\(test\)\]\s*mod tests\s*\{", text)[0]
    me = module_of(path, base)
    children = set(re.findall(r"^\s*(?:pub(?:\([a-z]+\))?\s+)?mod\s+(\w+)\s*;", text, re.M))
    out = set()
    # `use super::*`: everything of the parent.
    if re.search(r"\bsuper::\*", text):
        f = file_of(me[:-1], base)
        if f and f != path:
            out.add(f)
    for m in re.finditer(r"\b(crate|super|self|[a-z_][a-z0-9_]*)((?:::[A-Za-z_][A-Za-z0-9_]*)+|::\{)", text):
        head, rest = m.group(1), m.group(2)
        parts = [x for x in rest.split("::") if x and x != "{"]
        if head == "crate":
            mod = parts
        elif head == "super":
            mod = me[:-1] + parts
        elif head == "self":
            mod = me + parts
        elif head in children:
            mod = me + [head] + parts
        else:
            continue
        # `use super::{a, b}`: each name may be a module.
        if rest == "::{" or rest.endswith("::{"):
            brace = text[m.end():text.find("}", m.end())]
            for name in re.findall(r"[A-Za-z_]\w*", brace):
                f = file_of(mod + [name], base)
                if f: out.add(f)
        f = file_of(mod, base)
        if f and f != path:
            out.add(f)
    return out

problems = []
for crate, base in CRATES.items():
    files = []
    for d, _, fs in os.walk(base):
        files += [os.path.join(d, f) for f in fs if f.endswith(".rs")]
    graph = {f: imports(f, base) for f in files}
    # Cycles, by depth-first search.
    state, stack = {}, []
    def visit(f):
        state[f] = 1
        stack.append(f)
        for g in sorted(graph[f]):
            if state.get(g) == 1:
                cyc = stack[stack.index(g):] + [g]
                problems.append("cycle: " + " -> ".join(os.path.relpath(x, ROOT) for x in cyc))
            elif g not in state:
                visit(g)
        stack.pop()
        state[f] = 2
    for f in sorted(files):
        if f not in state:
            visit(f)
    for f in files:
        rel = os.path.relpath(f, ROOT)
        n = sum(1 for _ in open(f))
        if n > MAX_LINES and rel not in EXEMPT:
            problems.append(f"{rel}: {n} lines (more than {MAX_LINES})")
        code = re.sub(r"//[^\n]*", "", open(f).read())
        if crate == "crate" and not rel.startswith("src/cli/") and re.search(r"\bcrate::cli\b", code):
            problems.append(f"{rel}: names crate::cli outside src/cli/")

for p in problems:
    print(p)
print(f"check_layers: {len(problems)} problem(s)")
sys.exit(1 if problems else 0)
