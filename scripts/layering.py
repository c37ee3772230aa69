#!/usr/bin/env python3
"""Which source files of a crate import each other (a circle of any length).

    scripts/layering.py crates/siana-cli crates/siana-lab crates/xtask

Per crate, every `crate::…`, `super::…` and `self::…` path of each file
under src/ (comments and `#[cfg(test)] mod tests` left out, a `use` with
braces expanded) is resolved to the file that defines the module it names
(the longest prefix that is a file: `a/b.rs` or `a/b/mod.rs`); a path into
the crate's own library from its binary (`siana_cli::…`) counts too. A
module's `mod` declarations are not imports. Prints each strongly connected
group of more than one file, with the edges inside it, and exits 1 if there
is one.
"""

import re
import sys
from pathlib import Path


def strip(text):
    text = re.sub(r"#\[cfg\(test\)\]\s*mod tests\s*\{.*", "", text, flags=re.S)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    # String literals can hold `crate::` in prose: drop them.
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


def resolve(src, modules, segs):
    """The file of the longest prefix of segs that is a module."""
    for n in range(len(segs), -1, -1):
        key = tuple(segs[:n])
        if key in modules:
            return modules[key]
    return None


def crate_graph(crate):
    src = crate / "src"
    lib_name = None
    toml = (crate / "Cargo.toml").read_text()
    m = re.search(r'^name\s*=\s*"([^"]+)"', toml, re.M)
    if m:
        lib_name = m.group(1).replace("-", "_")
    files = sorted(src.rglob("*.rs"))
    modules = {tuple(module_of(src, f)): f for f in files}
    edges = {}
    for f in files:
        here = module_of(src, f)
        text = strip(f.read_text())
        paths = []
        for m in re.finditer(r"\buse\s+([^;]+);", text):
            paths.extend(expand(m.group(1)))
        paths.extend(re.findall(r"\b((?:crate|super|self|%s)(?:::\w+)+)" % (lib_name or "crate"), text))
        targets = set()
        for p in paths:
            p = re.sub(r"\s+as\s+\w+$", "", p.strip())
            segs = [s for s in p.split("::") if s]
            if not segs:
                continue
            if segs[0] in ("crate", lib_name):
                segs = segs[1:]
            elif segs[0] in ("super", "self"):
                # `self` is this module; each `super` one level up.
                base = list(here)
                while segs and segs[0] in ("super", "self"):
                    if segs[0] == "super":
                        base = base[:-1]
                    segs = segs[1:]
                segs = base + segs
            else:
                continue
            t = resolve(src, modules, segs)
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
