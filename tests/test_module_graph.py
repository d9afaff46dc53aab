"""No Rust module imports another that imports it back (issue: module cycles).

Each .rs file of a workspace crate is a module; an edge A -> B is a `crate::`, `super::` or
`self::` path in A that names module B (or an item in it). A parent's `mod`/`pub use` of its own
children is its facade, not an import, so edges from a mod.rs/lib.rs into its own subtree are
left out; everything else counts, including cousins through `crate::`.
"""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CRATES = ["drill_core", "drill_bag", "drill_ros", "drill_cli", "drill_msgs", "drill_nodes"]
PATH = re.compile(r"\b(crate|super|self)((?:::[a-z_][a-z0-9_]*)+)")


def module_of(src: Path, f: Path) -> tuple[str, ...]:
    parts = list(f.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def is_facade(f: Path) -> bool:
    return f.stem in ("mod", "lib", "main")


def graph(src: Path) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    files = [f for f in src.rglob("*.rs") if "bin" not in f.relative_to(src).parts]
    mods = {module_of(src, f): f for f in files}
    edges: dict[tuple[str, ...], set[tuple[str, ...]]] = {m: set() for m in mods}
    for m, f in mods.items():
        text = re.sub(r"//[^\n]*", "", f.read_text())
        # Where `super` points: a facade's super is its parent, a leaf's super is its folder.
        here = m if is_facade(f) else m[:-1]
        for base, rest in PATH.findall(text):
            segs = rest.strip(":").split("::")
            if base == "crate":
                start: tuple[str, ...] = ()
            elif base == "super":
                start = here[:-1] if is_facade(f) else here
                while segs and segs[0] == "super":
                    start, segs = start[:-1], segs[1:]
            else:
                start = m
            target = start
            for s in segs:
                if target + (s,) in mods:
                    target = target + (s,)
                else:
                    break
            if target == m or target not in mods:
                continue
            if is_facade(f) and target[: len(m)] == m:
                continue
            edges[m].add(target)
    return edges


def cycles(edges):
    found = []
    for a, outs in edges.items():
        for b in outs:
            if a < b and a in edges.get(b, set()):
                found.append((a, b))
    # Longer cycles: depth-first search for a back edge.
    state: dict = {}

    def visit(n, stack):
        state[n] = 1
        stack.append(n)
        for o in edges.get(n, ()):
            if state.get(o) == 1:
                found.append(tuple(stack[stack.index(o):]))
            elif o not in state:
                visit(o, stack)
        stack.pop()
        state[n] = 2

    for n in edges:
        if n not in state:
            visit(n, [])
    return found


def test_the_checker_sees_a_cycle(tmp_path):
    src = tmp_path / "src"
    (src / "cli").mkdir(parents=True)
    (src / "lib.rs").write_text("mod cli;\n")
    (src / "cli" / "mod.rs").write_text("mod args;\nmod run;\n")
    (src / "cli" / "args.rs").write_text("use super::run::RunArgs;\n")
    (src / "cli" / "run.rs").write_text("use super::args::Shared;\n")
    assert cycles(graph(src)), "args <-> run is a cycle"
    (src / "cli" / "args.rs").write_text("pub struct Shared;\n")
    assert not cycles(graph(src))


def test_no_module_cycles_in_the_workspace():
    bad = {}
    for c in CRATES:
        src = ROOT / c / "src"
        if src.is_dir():
            found = cycles(graph(src))
            if found:
                bad[c] = ["::".join(x) if isinstance(x[0], str) else " -> ".join("::".join(p) for p in x) for x in found]
    assert not bad, f"module cycles: {bad}"
