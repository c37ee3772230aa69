#!/usr/bin/env python3
"""Which source files of a crate import each other (a circle of any length).

    scripts/layering.py crates/siana-cli crates/siana-lab crates/xtask

Per crate, every path of each file under src/ (in a `use`, braces
expanded, or written out in the code: `crate::a::b`, `super::x`, a child
module's `jet::body_rate`, or a name a `use` brought in) is resolved to the
file that defines the module it names (the longest prefix that is a file:
`a/b.rs` or `a/b/mod.rs`); comments, string literals and
`#[cfg(test)]` modules are left out, and a path into the crate's own
library from its binary (`siana_cli::…`) counts too. A
module's `mod` declarations are not imports. Prints each strongly connected
group of more than one file, with the edges inside it, and exits 1 if there
is one.
"""

import re
import sys
from pathlib import Path


def strip(text):
    # Test modules sit at the end of a file: drop from the first one on.
    # (`#[cfg(test)]`, or a test module behind a feature: `#[cfg(all(test, …))]`.)
    text = re.sub(r"#\[cfg\((?:all\(\s*)?test\b[^\]]*\]\s*mod \w+\s*\{.*", "", text, flags=re.S)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    # Character and string literals can hold `"` or `crate::` in prose.
    text = re.sub(r"'(?:\\.|[^\\'\n])'", "' '", text)
    text = re.sub(r'"(?:\\[\s\S]|[^"\\])*"', '""', text)
    return text


def expand(path):
    """`a::{b, c::{d, e}}` → [a::b, a::c::d, a::c::e]."""
    m = re.match(r"^(.*?)\{(.*)\}$", path.strip())
    if not m:
        return [path.strip()]
    head, body = m.group(1), m.group(2)
    parts, depth, cur = [], 0, ""
    for ch in body:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    parts.append(cur)
    out = []
    for p in parts:
        p = p.strip()
        if p:
            out.extend(expand(head + p))
    return out


def module_of(src, f):
    """The module path (list) of file f under src."""
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return parts


def crate_graph(crate):
    src = crate / "src"
    lib_name = None
    toml = (crate / "Cargo.toml").read_text()
    m = re.search(r'^name\s*=\s*"([^"]+)"', toml, re.M)
    if m:
        lib_name = m.group(1).replace("-", "_")
    files = sorted(src.rglob("*.rs"))
    modules = {tuple(module_of(src, f)): f for f in files}
    file_module = {f: module_of(src, f) for f in files}

    def absolute(here, segs, aliases):
        """The path from the crate root, or None (an external crate)."""
        if not segs:
            return None
        if segs[0] in ("crate", lib_name):
            return segs[1:]
        if segs[0] in ("super", "self"):
            # `self` is this module; each `super` one level up.
            base = list(here)
            while segs and segs[0] in ("super", "self"):
                if segs[0] == "super":
                    base = base[:-1]
                segs = segs[1:]
            return base + segs
        if tuple(here + [segs[0]]) in modules:
            return list(here) + segs  # a child module of this one
        if segs[0] in aliases:
            return aliases[segs[0]] + segs[1:]
        return None

    # Pass 1: per file, its `use` paths and the names they bring in.
    uses, aliases, texts = {}, {}, {}
    for f in files:
        here = file_module[f]
        text = texts[f] = strip(f.read_text())
        found = []
        for m in re.finditer(r"\buse\s+([^;]+);", text):
            flat = re.sub(r"\s*::\s*", "::", re.sub(r"\s+", " ", m.group(1)))
            found.extend(expand(flat))
        uses[f] = found
        names = aliases[f] = {}
        for p in found:
            m = re.match(r"^(.*?)(?:\s+as\s+(\w+))?$", p.strip())
            segs = [x for x in m.group(1).split("::") if x]
            full = absolute(here, segs, names)
            if full is None or segs[-1] in ("*", "self"):
                continue
            names[m.group(2) or segs[-1]] = full

    def resolve(segs, depth=0):
        """The file defining segs: the longest prefix that is a module, and
        through a name that module imported (a re-export) to its source."""
        for n in range(len(segs), -1, -1):
            f = modules.get(tuple(segs[:n]))
            if f is None:
                continue
            if n < len(segs) and depth < 10:
                target = aliases[f].get(segs[n])
                if target is not None and target != segs[: n + 1]:
                    return resolve(target + segs[n + 1 :], depth + 1)
            return f
        return None

    # Pass 2: every path, in `use` and written out in the code (`a::b::c`).
    edges = {}
    for f in files:
        here = file_module[f]
        paths = [re.sub(r"\s+as\s+\w+$", "", p.strip()) for p in uses[f]]
        paths += re.findall(r"(?<![:\w])(\w+(?:::\w+)+)", texts[f])
        targets = set()
        for p in paths:
            full = absolute(here, [x for x in p.split("::") if x and x != "*"], aliases[f])
            if full is None:
                continue
            t = resolve(full)
            if t is not None and t != f:
                targets.add(t)
        edges[f] = targets
    return edges


def cycles(edges):
    """Strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in list(edges):
        if v not in index:
            visit(v)
    return out


def main():
    bad = False
    for crate in map(Path, sys.argv[1:] or ["crates/siana-cli", "crates/siana-lab"]):
        edges = crate_graph(crate)
        n = sum(len(t) for t in edges.values())
        found = cycles(edges)
        print(f"{crate}: {len(edges)} files, {n} imports between them, {len(found)} circles")
        for comp in found:
            bad = True
            members = set(comp)
            print("  circle:")
            for a in comp:
                for b in sorted(edges[a] & members):
                    print(f"    {a.relative_to(crate)} -> {b.relative_to(crate)}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
