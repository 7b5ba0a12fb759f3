"""The package's parts import downwards only and form no cycle (docs/architecture.md).

Every import of every module counts, also those inside functions: a lazy import is still a
dependency. A part may import its own layer or a lower one; two parts of one layer may not import
each other both ways.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "designcalc"
LAYERS = [("errors", "_version", "_jit", "timegrid", "optimize"), ("elements", "signals"), ("sdof",),
          ("chain", "runup", "sizing"), ("diagnosis",), ("files", "labels"), ("app",), ("sweep", "uncertainty", "report", "fit"), ("cli",)]
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}


def part_imports():
    """{(importing part, imported part): first module seen} over every module of the package."""
    edges = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE).with_suffix("").parts
        if rel in (("__init__",), ("__main__",)):
            continue  # the facade (lazy public API) and the entry point sit above every part
        pkg = ("designcalc",) + rel[:-1] + ((rel[-1],) if rel[-1] == "__init__" else ())
        pkg = pkg[:-1] if pkg[-1] == "__init__" else pkg
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = pkg[: len(pkg) - node.level + 1] if node.level else ()
                names = [".".join(base + tuple((node.module or "").split("."))).strip(".")]
                if names[0] == "designcalc":  # from designcalc import x: x is the part
                    names = [f"designcalc.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                parts = name.split(".")
                if parts[0] == "designcalc" and len(parts) > 1 and parts[1] != rel[0]:
                    edges.setdefault((rel[0], parts[1]), "/".join(rel))
    return edges


def test_every_part_has_a_layer():
    parts = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" or (p / "__init__.py").exists()) and p.stem not in ("__init__", "__main__")}
    assert parts == set(RANK), f"parts without a layer or layers without a part: {parts ^ set(RANK)}"


def test_imports_point_down_and_parts_form_no_cycle():
    edges = part_imports()
    upward = [f"{module} imports {b} (layer {RANK[b]} above {RANK[a]})" for (a, b), module in edges.items()
              if RANK[b] > RANK[a]]
    assert not upward, "\n".join(upward)
    cycles = [f"{a} <-> {b}" for (a, b) in edges if (b, a) in edges and a < b]
    assert not cycles, "\n".join(cycles)


#: what the report may not import: it renders the results bundle (designcalc.app.bundle), it does not
#: compute (style.md 12a): no solver, model or application module, lazily inside a function neither
REPORT_MAY_NOT_IMPORT = ("sdof", "chain", "runup", "sizing", "elements", "diagnosis", "app")
#: (report module, imported module) allowed, each with its reason
REPORT_ALLOWED = {
    # the entry points given a case (render_html(case), write_report(case, ...)) make its results
    # bundle by the one call compute() before rendering; no section imports the app
    ("report/registry", "designcalc.app.bundle"),
}


def report_imports():
    """[(report module, imported module)] for every import of designcalc.report, lazy ones included."""
    found = []
    for path in (PACKAGE / "report").rglob("*.py"):
        rel = path.relative_to(PACKAGE).with_suffix("").parts
        pkg = ("designcalc",) + rel[:-1]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = pkg[: len(pkg) - node.level + 1] if node.level else ()
                module = ".".join(base + tuple((node.module or "").split("."))).strip(".")
                names = [f"designcalc.{a.name}" for a in node.names] if module == "designcalc" else [module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            found += [("/".join(rel), name) for name in names]
    return found


def test_the_report_imports_no_solver_model_or_application_module():
    offending = [f"{module} imports {name}" for module, name in report_imports()
                 if name.split(".")[:2] in (["designcalc", p] for p in REPORT_MAY_NOT_IMPORT)
                 and (module, name) not in REPORT_ALLOWED]
    assert not offending, "\n".join(offending)
