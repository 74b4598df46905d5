"""The import rule of docs/architecture.md, read from the sources: every package imports only
the packages below it, no stage imports another stage, production code never imports the test
harness, and every package.xml declares what its code imports."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "ros_ws" / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())
STAGES = {"arm_ik", "arm_dynamics", "arm_impedance"}  # one package per pipeline stage

#: Which of our packages each package may import (docs/architecture.md, "Who may import whom").
ALLOWED = {
    "arm_model": set(),
    "arm_rostools": set(),
    "arm_coupling": set(),
    "arm_pipeline": {"arm_rostools"},
    **{stage: {"arm_model", "arm_pipeline"} for stage in STAGES},
    # the impedance's pilot models are the coupling's: its delay, its transfer functions
    "arm_impedance": {"arm_model", "arm_pipeline", "arm_coupling"},
    "arm_bringup": {"arm_model", "arm_rostools", "arm_pipeline", "arm_coupling", *STAGES},
}
#: Python modules that are ROS packages (declared by their own name in package.xml).
ROS_SUFFIXES = ("_msgs", "_srvs", "_interfaces")
ROS_MODULES = {"rclpy", "rosidl_parser", "rosidl_runtime_py", "builtin_interfaces"}
#: Python modules with a rosdep key.
PYTHON_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
               "numba": "python3-numba",
               "matplotlib": "python3-matplotlib", "mcap": "python3-mcap",
               "mcap_ros2": "python3-mcap-ros2", "zstandard": "python3-zstandard",
               "lz4": "python3-lz4", "pytest": "python3-pytest", "h5py": "python3-h5py",
               "tqdm": "python3-tqdm", "dask": "python3-dask",
               "distributed": "python3-distributed"}


def _modules(package: str) -> list[Path]:
    return sorted((SRC / package / package).rglob("*.py"))


def _imports(path: Path, package: str) -> set[str]:
    """Absolute dotted names imported by a module (relative imports resolved)."""
    tree = ast.parse(path.read_text(), str(path))
    module = list(path.relative_to(SRC / package).with_suffix("").parts)
    here = module[:-1]  # the package a relative import starts from (also for __init__)
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.add(name)
            out.update(f"{name}.{alias.name}" for alias in node.names)
    return out


def _declared(package: str) -> set[str]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag)}


def test_every_package_is_under_a_rule():
    assert set(PACKAGES) == set(ALLOWED), "a new package needs its place in docs/architecture.md"


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_follow_the_layers(package):
    bad = []
    for path in _modules(package):
        for name in _imports(path, package):
            top = name.split(".")[0]
            if top in ALLOWED and top != package and top not in ALLOWED[package]:
                bad.append(f"{path.relative_to(SRC)} imports {name}")
    assert not bad, "forbidden imports (docs/architecture.md):\n" + "\n".join(sorted(bad))


@pytest.mark.parametrize("package", PACKAGES)
def test_production_code_never_imports_the_test_harness(package):
    bad = [f"{path.relative_to(SRC)} imports {name}"
           for path in _modules(package) if "testing" not in path.relative_to(SRC).parts
           for name in _imports(path, package)
           if name == "arm_rostools.testing" or name.startswith("arm_rostools.testing.")]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_what_the_code_imports(package):
    needed: set[str] = set()
    for path in _modules(package):
        for name in _imports(path, package):
            top = name.split(".")[0]
            if top in ALLOWED and top != package:
                needed.add(top)
            elif top in ROS_MODULES or top.endswith(ROS_SUFFIXES):
                needed.add(top)
            elif top in PYTHON_KEYS:
                needed.add(PYTHON_KEYS[top])
    declared = _declared(package)
    missing = needed - declared
    assert not missing, f"{package}/package.xml lacks exec_depend {sorted(missing)}"
    # and nothing of ours or of ROS that the code does not use
    stale = {d for d in declared - needed
             if d in ALLOWED or d in ROS_MODULES or d.endswith(ROS_SUFFIXES)}
    assert not stale, f"{package}/package.xml declares unused {sorted(stale)}"


def test_the_rule_catches_a_forbidden_import(tmp_path, monkeypatch):
    """The checker itself: a stage importing another stage is reported."""
    fake = tmp_path / "arm_ik" / "arm_ik"
    fake.mkdir(parents=True)
    (fake / "bad.py").write_text("from arm_dynamics import max_moments\nfrom . import stage\n")
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    names = _imports(fake / "bad.py", "arm_ik")
    assert "arm_dynamics" in {n.split(".")[0] for n in names} and "arm_ik.stage" in names
    assert "arm_dynamics" not in ALLOWED["arm_ik"]


# --------------------------------------------------------------------------- verbs call libraries

#: The command line's packages: the only modules that define arguments (ros2bag's ``verb/``).
CLI_PACKAGES = {("arm_rostools", "cli"), ("arm_bringup", "cli")}


def _is_cli(name: str) -> bool:
    """Whether a dotted name is argparse or one of the command line's modules."""
    parts = name.split(".")
    return parts[0] == "argparse" or tuple(parts[:2]) in CLI_PACKAGES


def _is_program_entry(path: Path) -> bool:
    """A module run as a program: ``python -m pkg`` (``__main__.py``) or a script module with a
    top-level ``if __name__ == "__main__":`` block. Its command line is its own business."""
    if path.name == "__main__.py":
        return True
    tree = ast.parse(path.read_text(), str(path))
    return any(isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
               and isinstance(node.test.left, ast.Name) and node.test.left.id == "__name__"
               for node in tree.body)


def _argument_parsing_outside_the_cli(package: str) -> list[str]:
    bad = []
    for path in _modules(package):
        inside = path.relative_to(SRC / package / package).parts
        if (package, inside[0]) in CLI_PACKAGES or _is_program_entry(path):
            continue
        bad += [f"{path.relative_to(SRC)} imports {name}"
                for name in sorted(_imports(path, package)) if _is_cli(name)]
    return bad


@pytest.mark.parametrize("package", PACKAGES)
def test_only_the_cli_parses_arguments(package):
    """Verbs call libraries, never the reverse: a library module (a node, a tool) takes plain
    values; argparse and the cli modules are imported only in ``cli/`` and by program entries
    (``python -m`` modules, which hand their command line to the cli)."""
    bad = _argument_parsing_outside_the_cli(package)
    assert not bad, "argument parsing outside the cli:\n" + "\n".join(bad)


def test_the_cli_rule_catches_a_node_that_parses_arguments(tmp_path, monkeypatch):
    """The checker itself: a node module importing argparse or a cli module is reported, the
    package's ``__main__`` handing over to the cli is not."""
    fake = tmp_path / "arm_rostools" / "arm_rostools"
    (fake / "record").mkdir(parents=True)
    (fake / "cli").mkdir()
    (fake / "record" / "node.py").write_text(
        "import argparse\n\ndef main():\n    from ..cli.record import add_record_arguments\n")
    (fake / "record" / "__main__.py").write_text("from ..cli.record import main\nmain()\n")
    (fake / "cli" / "record.py").write_text("import argparse\n")
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    assert _argument_parsing_outside_the_cli("arm_rostools") == [
        "arm_rostools/arm_rostools/record/node.py imports argparse",
        "arm_rostools/arm_rostools/record/node.py imports arm_rostools.cli.record",
        "arm_rostools/arm_rostools/record/node.py imports arm_rostools.cli.record."
        "add_record_arguments"]


# --------------------------------------------------------------------------- a light parser

#: What building the ``arm`` parser must not import: a verb imports them when it runs.
HEAVY_MODULES = ("rclpy", "matplotlib", "mcap", "numba", "scipy", "numpy")


#: Run in a fresh interpreter: build the whole ``arm`` parser and format its help (what ``arm
#: --help`` and every verb's start pay), noting for each heavy module the chain of our source
#: files on the stack when it was first imported (the one after ``cli/main.py`` is the verb to
#: fix). Prints JSON.
_PARSER_PROBE = """
import json, sys, traceback
heavy, culprit = set(sys.argv[1:]), {}

def on_import(event, args):
    top = args[0].split(".")[0] if event == "import" else None
    if top in heavy and top not in culprit:
        ours = [f.filename.split("/ros_ws/src/")[1] for f in traceback.extract_stack()
                if "/ros_ws/src/" in f.filename]
        culprit[top] = " -> ".join(dict.fromkeys(ours)) or "?"

sys.addaudithook(on_import)
from arm_bringup.cli.main import build_parser
build_parser().format_help()
print(json.dumps({m: culprit.get(m, "?") for m in heavy if m in sys.modules}))
"""


@pytest.fixture(scope="module")
def parser_imports() -> dict[str, str]:
    """``{heavy module: the chain of our files that imported it}`` for every heavy module
    that building the ``arm`` parser imports."""
    done = subprocess.run([sys.executable, "-c", _PARSER_PROBE, *HEAVY_MODULES],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("module", HEAVY_MODULES)
def test_building_the_arm_parser_imports_nothing_heavy(parser_imports, module):
    """``arm --help`` and every ``arm`` subprocess start without rclpy and the numeric stack:
    a verb module imports them in its handler, not at module level."""
    assert module not in parser_imports, (
        f"building the arm parser imports {module} ({parser_imports[module]}): import it "
        "inside the verb's handler")


# ------------------------------------------------------------------------------ the module graph
#: arm_bringup's own layers, bottom up (docs/architecture.md): a module imports only modules of
#: its own layer or below; arm_bringup.studies may import the core and every package below
#: arm_bringup, never the orchestration or the CLI.
BRINGUP_LAYERS = (
    ("core", {"", "errors", "stages", "inputs", "logs", "compile", "run_stats"}),
    ("studies", {"studies"}),
    ("orchestration", {"batch", "sweep", "live", "supervisor", "monitor", "progress",
                       "vehicle_loop", "launch", "testing"}),
    ("cli", {"cli"}),
)
#: The most lines a module of the project's packages may have.
MAX_LINES = 600
#: A stage named by a string in the pipeline description ("pkg.module:Class"): an import the
#: description makes when it loads the stage.
_STAGE_STRING = re.compile(r"^(arm_\w+(?:\.\w+)*):\w+$")


def _module_name(path: Path, package: str) -> str:
    parts = list(path.relative_to(SRC / package).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _all_modules() -> dict[str, Path]:
    """Every module of the project's packages by dotted name (a package by its own name)."""
    return {_module_name(p, pkg): p for pkg in PACKAGES for p in _modules(pkg)}


def _is_type_checking(node: ast.AST) -> bool:
    """An ``if TYPE_CHECKING:`` block: imports for the type checker, never run."""
    return isinstance(node, ast.If) and (
        (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING")
        or (isinstance(node.test, ast.Attribute) and node.test.attr == "TYPE_CHECKING"))


def _targets(path: Path, package: str, modules: set[str]) -> set[str]:
    """The project's modules that ``path`` imports when it runs, anywhere in it (inside
    functions too; not under ``if TYPE_CHECKING:``):
    ``from P import N`` is the module P.N when there is one, else P; ``import P.Q`` is P.Q;
    a string "pkg.module:Class" (a stage the description loads) is pkg.module."""
    tree = ast.parse(path.read_text(), str(path))
    name = _module_name(path, package).split(".")
    here = name if path.name == "__init__.py" else name[:-1]
    typing_only = {id(n) for block in ast.walk(tree) if _is_type_checking(block)
                   for stmt in block.body for n in ast.walk(stmt)}
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names if alias.name in modules)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(here[:len(here) - (node.level - 1)]
                                + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                target = f"{base}.{alias.name}"
                out.add(target if target in modules else base)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            match = _STAGE_STRING.match(node.value)
            if match and match.group(1) in modules:
                out.add(match.group(1))
    return out & modules


def _graph() -> dict[str, set[str]]:
    modules = _all_modules()
    names = set(modules)
    return {m: _targets(p, m.split(".")[0], names) - {m} for m, p in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph) + 100))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


def test_no_import_cycle_among_our_modules():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles (imports inside functions count):\n" + "\n".join(
        " <-> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle_through_a_function_import():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_is_over_600_lines():
    long = {str(p.relative_to(SRC)): n for p in _all_modules().values()
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def _bringup_layer(module: str) -> int:
    head = (module.split(".") + [""])[1]
    for level, (_, heads) in enumerate(BRINGUP_LAYERS):
        if head in heads:
            return level
    raise AssertionError(f"{module}: a new arm_bringup module needs its layer "
                         "(BRINGUP_LAYERS, docs/architecture.md)")


def test_arm_bringup_modules_import_only_their_layer_or_below():
    bad = []
    for module, targets in _graph().items():
        if not module.startswith("arm_bringup"):
            continue
        level = _bringup_layer(module)
        for target in targets:
            if target.startswith("arm_bringup") and _bringup_layer(target) > level:
                bad.append(f"{module} ({BRINGUP_LAYERS[level][0]}) imports {target} "
                           f"({BRINGUP_LAYERS[_bringup_layer(target)][0]})")
    assert not bad, "arm_bringup's layers (docs/architecture.md):\n" + "\n".join(sorted(bad))


def test_the_graph_sees_function_imports_and_stage_strings():
    graph = _graph()
    assert "arm_bringup.sweep" in graph["arm_bringup.cli.study"]  # imported inside a function
    assert {"arm_ik.stage", "arm_dynamics.stage", "arm_impedance.stage"} <= \
        graph["arm_bringup.stages"]
