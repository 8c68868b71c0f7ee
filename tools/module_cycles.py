#!/usr/bin/env python3
"""Import cycles between the files and folders of a Rust source folder.

Usage: tools/module_cycles.py [--ignore-tests] [--edges] FOLDER

FOLDER is any folder of a crate's sources (`src`, `src/render`, ...). Every `.rs` file
under it is a node; file A depends on file B when A names an item of B's module by a
path: in a `use` declaration (`use super::x::Y`, `use crate::a::b`, `use self::c`, groups
`{...}` expanded) or anywhere in its code (`super::hud::draw_hud(...)`, a bare path through
a child module such as `ground::draw_ground` in a `mod.rs`). A path resolves to the
deepest module file it reaches (`super::capsule::Shade` is `capsule.rs` or
`capsule/mod.rs`; an item re-exported by a `mod.rs` counts as that `mod.rs`). Paths into
other crates or outside FOLDER are ignored, and so are comments, strings and doc links.
`crate::` is resolved from the crate root (the nearest folder above FOLDER holding
`lib.rs` or `main.rs`); paths that start with the package's own name (in `main.rs`,
`benches/`...) resolve the same way.

Two checks, both reported:
* file cycles: files that depend on each other, directly or through other files;
* folder cycles: in every folder, its files and sub-folders (each sub-folder standing for
  everything under it) that depend on each other — e.g. `a.rs` uses `b/x.rs` while
  `b/y.rs` uses `a.rs`, even where no file cycle exists.

A child module that imports from its parent `mod.rs` while the `mod.rs` imports from it is
a cycle too: to have none, a `mod.rs` may use its children, and they each other, but not
the other way up.

Test code (`#[cfg(test)]` items, and files declared `#[cfg(test)] mod x;`) counts unless
--ignore-tests. --edges lists every edge.
Exit status: 0 when there is no cycle, 1 when there is one, 2 on a usage error.
"""

import argparse
import os
import re
import sys
from collections import defaultdict

IDENT = r"[A-Za-z_][A-Za-z0-9_]*"


def strip_comments_and_strings(src):
    """The source with comments, strings and char literals blanked (newlines kept)."""
    out = []
    i, n = 0, len(src)

    def blank(text):
        return "".join("\n" if c == "\n" else " " for c in text)

    while i < n:
        c = src[i]
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(blank(src[i:j]))
            i = j
        elif src.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if src.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif src.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(src[i:j]))
            i = j
        elif re.match(r'(?:b|c)?r#*"', src[i:i + 260]) and (i == 0 or not re.match(r"\w", src[i - 1])):
            m = re.match(r'(?:b|c)?r(#*)"', src[i:])
            end = '"' + m.group(1)
            j = src.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append(blank(src[i:j]))
            i = j
        elif c == '"' or (c in "bc" and src.startswith('"', i + 1) and (i == 0 or not re.match(r"\w", src[i - 1]))):
            j = i + (1 if c == '"' else 2)
            while j < n and src[j] != '"':
                j += 2 if src[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(blank(src[i:j]))
            i = j
        elif c == "'":
            # A char literal ('a', '\n', '\u{1F600}', '"') or a lifetime ('a, 'static).
            if src.startswith("\\", i + 1):
                j = i + 1
                while j < n and src[j] != "'":
                    j += 2 if src[j] == "\\" else 1
                j = min(j + 1, n)
                out.append(blank(src[i:j]))
                i = j
            elif i + 2 < n and src[i + 2] == "'":
                out.append("   ")
                i += 3
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def matching_brace(code, open_at):
    """Index of the `}` closing the `{` at `open_at` (or the end)."""
    depth = 0
    for j in range(open_at, len(code)):
        if code[j] == "{":
            depth += 1
        elif code[j] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(code)


def blank_range(code, a, b):
    return code[:a] + "".join("\n" if c == "\n" else " " for c in code[a:b]) + code[b:]


def drop_test_items(code):
    """Blanks `#[cfg(test)]` items; returns the code and the names of `#[cfg(test)] mod x;`."""
    test_mods = set()
    pat = re.compile(r"#\s*\[\s*cfg\s*\(\s*test\s*\)\s*\]")
    pos = 0
    while True:
        m = pat.search(code, pos)
        if not m:
            return code, test_mods
        # The item runs to its first `;` or its `{...}` block, whichever comes first
        # (further attributes in between are part of it).
        j = m.end()
        while j < len(code) and code[j] not in "{;":
            if code[j] == "[":
                depth = 0
                while j < len(code):
                    depth += {"[": 1, "]": -1}.get(code[j], 0)
                    if depth == 0:
                        break
                    j += 1
            j += 1
        if j < len(code) and code[j] == ";":
            mm = re.search(r"\bmod\s+(" + IDENT + r")\s*$", code[m.end():j])
            if mm:
                test_mods.add(mm.group(1))
            end = j + 1
        else:
            end = matching_brace(code, j) + 1
        code = blank_range(code, m.start(), end)
        pos = m.start()


def expand_use_tree(text):
    """The paths of a `use` tree: `a::{b, c::{self, D as E}, *}` → [[a,b],[a,c],[a,c,D],[a]]."""
    tokens = re.findall(IDENT + r"|::|[{},*]", text)
    pos = 0

    def tree(prefix):
        nonlocal pos
        paths = []
        path = list(prefix)
        while pos < len(tokens):
            t = tokens[pos]
            if t == "{":
                pos += 1
                while pos < len(tokens) and tokens[pos] != "}":
                    paths += tree(path)
                    if pos < len(tokens) and tokens[pos] == ",":
                        pos += 1
                pos += 1
                return paths
            if t == "*":
                pos += 1
                paths.append(path)
                return paths
            if t in (",", "}"):
                break
            if t == "::":
                pos += 1
                continue
            if t == "as":
                pos += 2  # the alias
                continue
            if t == "self":
                if path:  # `a::{self}` is `a`; a leading `self::` is relative
                    pos += 1
                    continue
            path.append(t)
            pos += 1
        paths.append(path)
        return paths

    out = []
    while pos < len(tokens):
        out += tree([])
        if pos < len(tokens) and tokens[pos] in (",", "}"):
            pos += 1
    return [p for p in out if p]


class Crate:
    def __init__(self, root, name):
        self.root = root
        self.name = name

    def module_file(self, path):
        """The file of the module at `path` (a list of names), or None."""
        if not path:
            for f in ("lib.rs", "main.rs"):
                if os.path.isfile(os.path.join(self.root, f)):
                    return os.path.join(self.root, f)
            return None
        base = os.path.join(self.root, *path)
        if os.path.isfile(base + ".rs"):
            return base + ".rs"
        if os.path.isfile(os.path.join(base, "mod.rs")):
            return os.path.join(base, "mod.rs")
        return None

    def module_path(self, file):
        """The module path of a source file under the crate root."""
        rel = os.path.relpath(file, self.root)
        parts = rel[:-3].split(os.sep)
        if parts[-1] == "mod":
            parts = parts[:-1]
        if parts in (["lib"], ["main"]):
            parts = []
        return parts

    def deepest_file(self, path):
        """The file of the deepest module `path` reaches (its longest module prefix)."""
        best = self.module_file([])
        for k in range(1, len(path) + 1):
            f = self.module_file(path[:k])
            if f is None:
                break
            best = f
        return best


def resolve(crate, cur, segs):
    """The file a path `segs` used in module `cur` refers to, or None (another crate)."""
    if not segs:
        return None
    first = segs[0]
    if first in ("crate", "$crate") or (crate.name and first == crate.name):
        full = segs[1:]
    elif first in ("self", "super"):
        full = list(cur)
        k = 0
        if segs[0] == "self":
            k = 1
        while k < len(segs) and segs[k] == "super":
            if not full:
                return None
            full.pop()
            k += 1
        full += segs[k:]
    elif crate.module_file(list(cur) + [first]) is not None:
        full = list(cur) + segs  # a child module, in scope by its name
    else:
        return None
    return crate.deepest_file(full)


def file_edges(crate, file, ignore_tests):
    """Edges from `file`: {target file: [(line, path text)]}."""
    with open(file, encoding="utf-8") as fh:
        src = fh.read()
    code = strip_comments_and_strings(src)
    code = re.sub(r"\bpub\s*\(\s*in\s+[^)]*\)", lambda m: " " * len(m.group(0)), code)
    if ignore_tests:
        code, _ = drop_test_items(code)
    file_mod = crate.module_path(file)
    # Inline modules: their spans, for the module a path is written in.
    inline = []
    for m in re.finditer(r"\bmod\s+(" + IDENT + r")\s*\{", code):
        o = m.end() - 1
        inline.append((o, matching_brace(code, o), m.group(1)))

    def module_at(pos):
        names = [name for (a, b, name) in sorted(inline) if a < pos < b]
        return file_mod + names

    def line_of(pos):
        return code.count("\n", 0, pos) + 1

    edges = defaultdict(list)

    def add(pos, segs, text):
        target = resolve(crate, module_at(pos), segs)
        if target and os.path.abspath(target) != os.path.abspath(file):
            edges[os.path.abspath(target)].append((line_of(pos), " ".join(text.split())))

    # `use` declarations, then blank them so their paths are not seen twice.
    for m in list(re.finditer(r"\buse\s+([^;]*);", code)):
        for segs in expand_use_tree(m.group(1)):
            if m.group(1).lstrip().startswith("::"):
                continue  # `use ::x` names an extern crate
            add(m.start(), segs, "use " + m.group(1) + ";")
        code = blank_range(code, m.start(), m.end())
    # Paths in code: from crate/self/super, or through a child module by its name.
    path_re = re.compile(
        r"(?<![\w:.$])(\$?" + IDENT + r")((?:\s*::\s*" + IDENT + r")+)"
    )
    for m in path_re.finditer(code):
        segs = [m.group(1)] + re.findall(IDENT, m.group(2))
        add(m.start(), segs, m.group(0))
    return edges


def sccs(nodes, succ):
    """Strongly connected components (Tarjan), each a sorted list."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(succ.get(v, ())):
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
            out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return sorted(out)


def a_cycle(comp, succ):
    """A shortest cycle through the first node of the component."""
    inside = set(comp)
    start = comp[0]
    prev = {start: None}
    queue = [start]
    while queue:
        nxt = []
        for v in queue:
            for w in sorted(succ.get(v, ())):
                if w not in inside:
                    continue
                if w == start:
                    path = [v]
                    while prev[path[-1]] is not None:
                        path.append(prev[path[-1]])
                    return list(reversed(path)) + [start]
                if w not in prev:
                    prev[w] = v
                    nxt.append(w)
        queue = nxt
    return [start, start]


def package_name(root):
    d = os.path.abspath(root)
    for _ in range(4):
        toml = os.path.join(d, "Cargo.toml")
        if os.path.isfile(toml):
            with open(toml, encoding="utf-8") as fh:
                text = fh.read()
            m = re.search(r'^\s*\[package\][^\[]*?^\s*name\s*=\s*"([^"]+)"', text, re.M | re.S)
            return m.group(1).replace("-", "_") if m else None
        d = os.path.dirname(d)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder")
    ap.add_argument("--ignore-tests", action="store_true", help="leave #[cfg(test)] items out")
    ap.add_argument("--edges", action="store_true", help="list every edge")
    args = ap.parse_args()
    folder = os.path.abspath(args.folder)
    if not os.path.isdir(folder):
        print(f"module_cycles: {args.folder} is not a folder", file=sys.stderr)
        return 2
    root = folder
    while not any(os.path.isfile(os.path.join(root, f)) for f in ("lib.rs", "main.rs")):
        parent = os.path.dirname(root)
        if parent == root:
            print(f"module_cycles: no lib.rs or main.rs above {args.folder}", file=sys.stderr)
            return 2
        root = parent
    crate = Crate(root, package_name(root))

    files = []
    for d, dirs, names in os.walk(folder):
        dirs.sort()
        files += [os.path.join(d, f) for f in sorted(names) if f.endswith(".rs")]
    rel = lambda f: os.path.relpath(f, folder)
    graph = {}
    evidence = {}
    # Files that are test code as a whole: declared `#[cfg(test)] mod name;` by their parent.
    test_files = set()
    if args.ignore_tests:
        for f in files:
            with open(f, encoding="utf-8") as fh:
                text = strip_comments_and_strings(fh.read())
            base = os.path.dirname(f) if os.path.basename(f) in ("mod.rs", "lib.rs", "main.rs") \
                else os.path.splitext(f)[0]
            for m in re.finditer(r"#\[cfg\(test\)\]\s*(?:pub(?:\s*\([^)]*\))?\s+)?mod\s+(" + IDENT + r")\s*;", text):
                for cand in (os.path.join(base, m.group(1) + ".rs"), os.path.join(base, m.group(1), "mod.rs")):
                    test_files.add(os.path.abspath(cand))
    for f in files:
        edges = {} if os.path.abspath(f) in test_files else file_edges(crate, f, args.ignore_tests)
        graph[f] = set()
        for t, where in edges.items():
            if t.startswith(folder + os.sep) and t in set(files):
                graph[f].add(t)
                evidence[(f, t)] = where
    n_edges = sum(len(v) for v in graph.values())
    tests = "test code left out" if args.ignore_tests else "test code included"
    print(f"module_cycles: {args.folder}: {len(files)} files, {n_edges} file edges ({tests})")
    if args.edges:
        for f in files:
            for t in sorted(graph[f]):
                line = evidence[(f, t)][0][0]
                print(f"  {rel(f)} -> {rel(t)}  (line {line})")

    found = False
    # File cycles.
    file_cycles = [c for c in sccs(files, graph) if len(c) > 1]
    for comp in file_cycles:
        found = True
        cyc = a_cycle(comp, graph)
        print("file cycle: " + " -> ".join(rel(f) for f in cyc))
        if len(comp) > len(cyc) - 1:
            print("  (component: " + ", ".join(rel(f) for f in comp) + ")")
        for a, b in zip(cyc, cyc[1:]):
            line, text = evidence[(a, b)][0]
            print(f"  {rel(a)}:{line}: {text}")
    if not file_cycles:
        print("file cycles: none")

    # Folder cycles: in each folder, its files and sub-folders.
    dirs = sorted({os.path.dirname(f) for f in files} | {folder})
    all_dirs = set()
    for d in dirs:
        while d.startswith(folder):
            all_dirs.add(d)
            if d == folder:
                break
            d = os.path.dirname(d)
    folder_cycles = 0
    for d in sorted(all_dirs):

        def unit(f):
            r = os.path.relpath(f, d)
            if r.startswith(".."):
                return None
            head = r.split(os.sep)[0]
            return head if head.endswith(".rs") and os.sep not in r else head + "/"

        succ = defaultdict(set)
        why = {}
        for f in files:
            uf = unit(f)
            if uf is None:
                continue
            for t in sorted(graph[f]):
                ut = unit(t)
                if ut is None or ut == uf:
                    continue
                succ[uf].add(ut)
                why.setdefault((uf, ut), (f, t))
        units = set(succ) | {u for s in succ.values() for u in s}
        for comp in sccs(units, succ):
            if len(comp) < 2 or all(not u.endswith("/") for u in comp):
                continue  # files only: reported as a file cycle (or none at all)
            folder_cycles += 1
            found = True
            cyc = a_cycle(comp, succ)
            where = rel(d) if d != folder else "."
            print(f"folder cycle in {where}: " + " -> ".join(cyc))
            for a, b in zip(cyc, cyc[1:]):
                f, t = why[(a, b)]
                line, text = evidence[(f, t)][0]
                print(f"  {rel(f)}:{line} -> {rel(t)}: {text}")
    if not folder_cycles:
        print("folder cycles: none")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
