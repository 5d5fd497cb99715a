"""docs/architecture.md's layering rule, checked: every import of one part of the package by
another (at module level or inside a function, `import refrender.X` or `from refrender.X
import ...`) goes from a higher layer to a lower one. The package's face (`refrender`
itself: `__version__`) may be imported from anywhere."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "refrender"

# lowest first; the same list as docs/architecture.md, "The layout at a glance"
LAYERS = [
    ("errors", "atomicfile", "pngfile", "htmlpage", "progress", "provenance"),
    ("jitcache", "signals", "inputfiles"),
    ("raster", "golden", "compile_notice"),
    ("scene",),
    ("port", "precompile"),
    ("web", "distributed"),
    ("commands",),
    ("cli",),              # loads refrender.commands.NAME by importlib (cli.COMMANDS)
    ("__main__",),
]
LEVEL = {part: i for i, parts in enumerate(LAYERS) for part in parts}


def part_of(dotted: str) -> str | None:
    """'refrender.scene.frame.passes' -> 'scene'; the package's own face -> None."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 and parts[1] not in ("__version__", "__init__") else None


def imports(path: Path):
    """(line, imported part) for each import of another part of refrender in path."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = ([f"refrender.{a.name}" for a in node.names] if node.module == "refrender"
                     else [node.module])
        else:
            continue
        for name in names:
            if name.startswith("refrender.") and part_of(name):
                yield node.lineno, part_of(name)


def test_every_part_has_a_layer():
    parts = {p.stem if p.is_file() else p.name for p in ROOT.iterdir()
             if (p.is_file() and p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()}
    assert parts == set(LEVEL), (sorted(parts - set(LEVEL)), sorted(set(LEVEL) - parts))


def test_no_import_runs_upward_or_sideways():
    wrong = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent)
        here = part_of(".".join(rel.with_suffix("").parts))
        if here is None:                      # refrender/__init__.py, the package's face
            continue
        for line, there in imports(path):
            if there != here and LEVEL[there] >= LEVEL[here]:
                wrong.append(f"{rel}:{line}: {here} (layer {LEVEL[here]}) imports {there} (layer {LEVEL[there]})")
    assert not wrong, "\n".join(wrong)


def test_the_check_sees_a_function_level_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from refrender.commands import render\n    import refrender.web.app\n")
    assert list(imports(probe)) == [(2, "commands"), (3, "web")]
