"""The project's source files a script uses: the script and every project module it imports,
transitively (imports inside functions included), for the Makefile's dependencies.

    /usr/bin/python3 -m engines.run.deps yade_scripts/calving.py analysis/calving_figures.py

prints the files, relative to the checkout, one per line, sorted.  Reads the sources only
(``ast``); imports nothing of what it lists.
"""
import ast
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PACKAGES = ("engines", "analysis", "yade_scripts")


def module_file(name):
    """The source file of project module ``name`` (a.b.c), or None if it is not the project's."""
    if name.split(".")[0] not in PACKAGES:
        return None
    base = os.path.join(ROOT, *name.split("."))
    for path in (base + ".py", os.path.join(base, "__init__.py")):
        if os.path.isfile(path):
            return path
    return None


def package_of(path):
    """Dotted package of a project file (its folder), or None for a file outside the packages."""
    rel = os.path.relpath(os.path.dirname(path), ROOT)
    parts = [] if rel == "." else rel.split(os.sep)
    return ".".join(parts) if parts and parts[0] in PACKAGES else None


def imported(path):
    """Dotted names of the modules ``path`` imports (``from p import m`` gives p and p.m)."""
    with open(path) as f:
        tree = ast.parse(f.read(), path)
    names = []
    pkg = package_of(path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if pkg is None:
                    continue
                parts = pkg.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module
            names.append(base)
            names += [f"{base}.{a.name}" for a in node.names]
    return names


def closure(scripts):
    """Every project file the scripts use, the scripts and the packages' __init__ files included."""
    seen, todo = set(), [os.path.abspath(s) for s in scripts]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in imported(path):
            parts = name.split(".")
            for k in range(1, len(parts) + 1):       # a.b.c loads a and a.b first
                f = module_file(".".join(parts[:k]))
                if f and f not in seen:
                    todo.append(f)
    return sorted(os.path.relpath(p, ROOT) for p in seen)


def main(argv):
    if not argv:
        print("usage: python3 -m engines.run.deps SCRIPT...", file=sys.stderr)
        return 2
    missing = [s for s in argv if not os.path.isfile(s)]
    if missing:
        print(f"error: no such script: {missing[0]}", file=sys.stderr)
        return 2
    print("\n".join(closure(argv)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
