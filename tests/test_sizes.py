"""Size limits that keep each piece readable at a glance: no Python function
over 50 lines and no class over 120, no GLSL function over 50, no module of
the page over 150."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FUNCTION, CLASS, GLSL_FUNCTION, JS_MODULE = 50, 120, 50, 150


def glsl_functions(text):
    """(name, lines) of each top-level function of a GLSL source: a header
    at depth 0 that is no declaration, to the brace that closes it."""
    out, depth, start, name = [], 0, None, None
    for i, line in enumerate(text.split("\n")):
        code = re.sub(r"//.*", "", line)
        if depth == 0 and start is None:
            header = re.match(r"\s*(?:\w+\s+)+(\w+)\s*\(", code)
            if header and not code.rstrip().endswith(";") and not code.lstrip().startswith("#"):
                start, name = i, header.group(1)
        depth += code.count("{") - code.count("}")
        if start is not None and depth == 0 and "}" in code:
            out.append((name, i - start + 1))
            start = None
    return out


def test_glsl_functions_are_found():
    text = "uniform int n;\nfloat f(float x);\nfloat f(float x) {\n    if (x > 0.0) {\n        return x;\n    }\n" \
           "    return -x;\n}\n\nvec2 g(vec2 a,\n       vec2 b) {\n    return a + b;\n}\n"
    assert glsl_functions(text) == [("f", 6), ("g", 4)]


def test_python_functions_and_classes_are_short():
    long = []
    for path in sorted((ROOT / "app").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                lines = node.end_lineno - node.lineno + 1
                limit = CLASS if isinstance(node, ast.ClassDef) else FUNCTION
                if lines > limit:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {lines} lines (at most {limit})")
    assert not long, "\n".join(long)


def test_glsl_functions_are_short():
    sources = sorted(p for p in (ROOT / "shaders").iterdir() if p.suffix in (".glsl", ".frag", ".vert"))
    found = {p.name: glsl_functions(p.read_text()) for p in sources}
    assert sum(len(f) for f in found.values()) > 50            # the parser sees the shaders' functions
    long = [f"{name}: {function} {lines} lines" for name, fs in found.items() for function, lines in fs
            if lines > GLSL_FUNCTION]
    assert not long, "\n".join(long)


def test_the_pages_modules_are_short():
    long = [f"{p.name}: {n} lines" for p in sorted((ROOT / "app" / "web" / "page").glob("*.js"))
            if (n := len(p.read_text().splitlines())) > JS_MODULE]
    assert not long, "\n".join(long)
