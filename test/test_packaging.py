"""The package declares itself: one version, dependencies in pyproject.toml mirrored in package.xml,
every third-party import declared, and ``import msv_planner`` free of the optional stacks."""

import ast
import importlib.metadata
import json
import re
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import msv_planner

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
PACKAGE_XML = ET.parse(ROOT / "package.xml").getroot()

#: PyPI distribution (normalised name) -> its package.xml keys (rosdep keys or ROS packages).
ROSDEP = {
    "numpy": ["python3-numpy"],
    "scipy": ["python3-scipy"],
    "pin": ["pinocchio"],
    "coal": ["coal"],
    "casadi": ["casadi-pip"],
    "shapely": ["python3-shapely"],
    "pyyaml": ["python3-yaml"],
    "tqdm": ["python3-tqdm"],
    "numba": ["python3-numba"],
    "toppra": ["python3-toppra-pip"],
    "matplotlib": ["python3-matplotlib"],
    "ros-jazzy-rclpy": ["rclpy", "rcl_interfaces", "builtin_interfaces", "ament_index_python"],
    "ros-jazzy-common-interfaces": [
        "std_msgs",
        "geometry_msgs",
        "nav_msgs",
        "shape_msgs",
        "trajectory_msgs",
        "visualization_msgs",
    ],
    "pytest": ["python3-pytest"],
    "pytest-xdist": ["python3-pytest-xdist"],
    "hypothesis": ["python3-hypothesis"],
    "psutil": ["python3-psutil"],
}
#: Declared in pyproject.toml, deliberately not in package.xml.
NOT_MIRRORED = {
    "ruff": "a linter run by scripts/test.sh, not by colcon test",
    "dask": "experiments extra: optional",
    "distributed": "experiments extra: optional",
    "ompl": "experiments extra: optional (PyPI bindings, no rosdep key)",
}
#: package.xml keys that stand for no PyPI dependency of pyproject.toml.
ROS_ONLY = {"msv_planner_msgs": "built from this repository", "action_msgs": "ROS tests only"}

#: import name -> PyPI distribution, where they differ
DISTRIBUTION_OF = {"pinocchio": "pin", "yaml": "pyyaml", "mpl_toolkits": "matplotlib"}
#: imports guarded by ``try: ... except ImportError`` (used when installed)
OPTIONAL_IMPORTS = {"threadpoolctl"}
#: ROS packages importable with the ros extra (from ros-jazzy-rclpy, -common-interfaces, ...)
ROS_IMPORTS = {
    "rclpy",
    "rcl_interfaces",
    "builtin_interfaces",
    "action_msgs",
    "ament_index_python",
    "msv_planner_msgs",
} | set(ROSDEP["ros-jazzy-common-interfaces"])


def normalise(requirement: str) -> str:
    """The distribution name of a requirement string, PEP 503-normalised."""
    name = re.match(r"[A-Za-z0-9._-]+", requirement).group(0)
    return re.sub(r"[-_.]+", "-", name).lower()


def extra(name: str) -> set[str]:
    return {normalise(r) for r in PROJECT["optional-dependencies"][name]}


CORE = {normalise(r) for r in PROJECT["dependencies"]}


def package_xml_keys(*tags: str) -> set[str]:
    return {e.text.strip() for tag in tags for e in PACKAGE_XML.iter(tag)}


def test_one_version():
    assert PACKAGE_XML.find("version").text == PROJECT["version"]
    assert msv_planner.__version__ == PROJECT["version"], "reinstall: bash scripts/setup.sh"
    assert importlib.metadata.version("msv_planner") == PROJECT["version"]
    assert "version=" not in (ROOT / "setup.py").read_text()


def test_every_dependency_is_mapped_and_runtime_ones_are_in_package_xml():
    every = CORE.union(*(extra(name) for name in PROJECT["optional-dependencies"]))
    unmapped = every - ROSDEP.keys() - NOT_MIRRORED.keys()
    assert not unmapped, f"say in ROSDEP or NOT_MIRRORED how package.xml mirrors {unmapped}"
    runtime = package_xml_keys("depend", "exec_depend")
    for dist in CORE | extra("trajectory") | extra("plot") | extra("ros"):
        missing = set(ROSDEP[dist]) - runtime
        assert not missing, f"{dist}: package.xml lacks exec_depend {missing}"
    tests = package_xml_keys("depend", "test_depend")
    for dist in extra("test") - NOT_MIRRORED.keys():
        assert set(ROSDEP[dist]) <= tests, f"{dist}: package.xml lacks test_depend {ROSDEP[dist]}"


def test_package_xml_lists_nothing_pyproject_does_not_declare():
    every = CORE.union(*(extra(name) for name in PROJECT["optional-dependencies"]))
    declared = {key for dist in every & ROSDEP.keys() for key in ROSDEP[dist]}
    extra_keys = package_xml_keys("depend", "exec_depend", "test_depend") - declared
    assert extra_keys <= ROS_ONLY.keys(), f"not in pyproject.toml: {extra_keys - ROS_ONLY.keys()}"


def third_party_imports(folder: Path) -> dict[str, set[str]]:
    """Top-level modules imported anywhere in ``folder`` (lazy imports included) that are neither
    the standard library nor msv_planner, with the files importing them."""
    found: dict[str, set[str]] = {}
    for path in sorted(folder.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top != "msv_planner":
                    found.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return found


@pytest.mark.parametrize(
    ("layer", "allowed"),
    [
        ("geometry", lambda: CORE),
        ("systems", lambda: CORE),
        ("metric", lambda: CORE),
        ("planning", lambda: CORE | extra("trajectory") | extra("plot")),
        ("ros", lambda: CORE | extra("ros")),
        ("experiments", lambda: CORE | extra("ros") | extra("experiments")),
    ],
)
def test_every_third_party_import_is_declared(layer, allowed):
    imports = third_party_imports(ROOT / "msv_planner" / layer)
    ros = ROS_IMPORTS if layer in ("ros", "experiments") else set()
    undeclared = {
        name: files
        for name, files in imports.items()
        if name not in ros | OPTIONAL_IMPORTS
        and normalise(DISTRIBUTION_OF.get(name, name)) not in allowed()
    }
    assert not undeclared, f"imported by msv_planner/{layer} but not declared: {undeclared}"


def test_the_layers_load_no_optional_stack():
    """The core (and its lazy imports) loads neither ROS nor the experiments' stack."""
    code = (
        "import json, sys; import msv_planner, msv_planner.planning; "
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout))
    heavy = {"rclpy", "dask", "distributed", "matplotlib", "ompl", "toppra", "msv_planner_msgs"}
    assert not loaded & heavy, f"import msv_planner loads {sorted(loaded & heavy)}"


def module_imports(root: Path) -> dict[str, set[str]]:
    """``{module: modules of the package it imports at module level}`` (imports inside functions
    and ``if TYPE_CHECKING:`` blocks left out; ``from pkg import name`` counts as an import of
    ``pkg.name`` when that is a module, else of ``pkg``)."""
    files = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path

    def imported(body: list[ast.stmt], name: str, package: bool) -> set[str]:
        found = set()
        for node in body:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            if isinstance(node, (ast.If, ast.Try)):
                nested = [*node.body, *node.orelse, *getattr(node, "finalbody", [])]
                nested += [s for handler in getattr(node, "handlers", []) for s in handler.body]
                found |= imported(nested, name, package)
            elif isinstance(node, ast.Import):
                found |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parent = name.split(".")[: len(name.split(".")) - node.level + package]
                    base = ".".join(parent + ([node.module] if node.module else []))
                for alias in node.names:
                    found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in files else base)
        return found

    return {
        name: imported(ast.parse(path.read_text()).body, name, path.name == "__init__.py")
        & set(files) - {name}
        for name, path in files.items()
    }


def test_no_module_level_import_cycle():
    import graphlib

    graph = module_imports(ROOT / "msv_planner")
    assert len(graph) > 50 and graph["msv_planner.metric.swept_volume"]  # the walk sees imports
    try:
        list(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as error:
        pytest.fail(f"module-level import cycle: {' -> '.join(error.args[1])}")


def test_the_cycle_check_finds_a_cycle(tmp_path):
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from pkg.b import g\n\ndef f():\n    import pkg.c\n")
    (package / "b.py").write_text("from . import a\n")
    (package / "c.py").write_text("import pkg.a\n")
    graph = module_imports(package)
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.a"}  # f's import left out
    assert graph["pkg.c"] == {"pkg.a"}
