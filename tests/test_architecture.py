"""The folder tree is the architecture: imports run one way, with no cycle, function-local
imports counted, and no module imports another's private names."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PARTS = ("framework", "elements", "materials", "problems")


def modules():
    out = {}
    for part in PARTS:
        for path in (ROOT / part).rglob("*.py"):
            rel = path.relative_to(ROOT).with_suffix("")
            out[".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)] = path
    return out


def imports(mods):
    """``{module: {(imported module, name)}}`` of every relative import, anywhere in the module."""
    out = {}
    for name, path in mods.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = ".".join(package[:len(package) - node.level + 1] + (node.module.split(".") if node.module else []))
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    found.add((full if full in mods else base, alias.name))
        out[name] = found
    return out


def test_no_import_cycles():
    mods = modules()
    graph = {m: {t for t, _ in deps if t in mods and t != m} for m, deps in imports(mods).items()}
    state, cycles = {}, []

    def visit(m, path):
        state[m] = "open"
        for t in sorted(graph[m]):
            if state.get(t) == "open":
                cycles.append(path[path.index(t):] + [t])
            elif t not in state:
                visit(t, path + [t])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles[:5])


def test_no_private_name_crosses_a_module():
    crossings = [(m, t, n) for m, deps in imports(modules()).items() for t, n in deps
                 if n.startswith("_") and not n.startswith("__") and t != m]
    assert not crossings, crossings


def test_the_generic_core_names_no_string_problem():
    """framework/ imports nothing from the folders above it (elements, materials, problems)."""
    mods = modules()
    upward = [(m, t) for m, deps in imports(mods).items() if m.startswith("framework") for t, _ in deps
              if t.split(".")[0] in ("elements", "materials", "problems")]
    assert not upward, upward


def test_groups_and_loads_are_asked_not_probed():
    """framework/ reads what groups, loads and models declare (``D``, ``volume``, ``ground_level``,
    ``acts_on``, ``xi_given``), never ``getattr``/``hasattr`` on them."""
    import re

    probe = re.compile(r"\b(getattr|hasattr)\((group|g|load|ld|model|m)\b")
    found = [(str(path.relative_to(ROOT)), k + 1) for path in (ROOT / "framework").rglob("*.py")
             for k, line in enumerate(path.read_text().splitlines()) if probe.search(line)]
    assert not found, found


def test_no_water_in_the_core():
    """The water domain is a package of problems/: no module of framework/ defines a seabed,
    a current, drag, added mass, buoyancy or a line's axial damping."""
    water = {"Seabed", "Current", "MorisonDrag", "AddedMass", "Buoyancy", "PointDrag", "AxialDamping"}
    defined = [(str(path.relative_to(ROOT)), node.name) for path in (ROOT / "framework").rglob("*.py")
               for node in ast.walk(ast.parse(path.read_text())) if isinstance(node, ast.ClassDef) and node.name in water]
    assert not defined, defined
    from cosserat_strings.problems import water as package

    assert water <= set(package.__all__)


def test_every_dynamic_problem_runs_the_one_template():
    """Every built-in problem that runs in time derives from TimeDependent, and no problem
    module creates an integrator itself (each would copy the template and could drop options)."""
    from cosserat_strings.framework.meta import registry
    from cosserat_strings.framework.meta.problem import Dynamic
    from cosserat_strings.framework.meta.settings import TimeDependent

    loose = [name for name, cls in registry.problems.items() if cls.__module__.startswith("cosserat_strings.problems")
             and issubclass(cls, Dynamic) and not issubclass(cls, TimeDependent)]
    assert not loose, loose
    calls = [(str(path.relative_to(ROOT)), node.lineno) for path in (ROOT / "problems").glob("*.py")
             for node in ast.walk(ast.parse(path.read_text()))
             if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) == "create_integrator"]
    assert not calls, calls
