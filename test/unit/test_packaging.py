"""The codebase as a ROS engineer picks it up: layers that point one way,
packages pip and colcon install, commands each names, and what each install
pulls (the colcon build itself: graph/test_colcon.py)."""

import ast
import configparser
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from repository import PACKAGES, PYPROJECT, ROOT

# Each package may import these of ours: the layers point down only.
MAY_IMPORT = {
    "stig_interfaces_py": set(),
    "stig_signal_world": {"stig_interfaces_py"},
    # Only its host process, which runs the radio emulation's field shard beside the drones
    # (DRONE_MODULES_THAT_SEE_THE_WORLD).
    "stig_swarm_drone": {"stig_interfaces_py", "stig_signal_world"},
    "stig_fire_sim": {"stig_interfaces_py"},
    "stig_mission": {"stig_interfaces_py"},
    "stig_bringup": set(PACKAGES),
}
DRONE_MODULES_THAT_SEE_THE_WORLD = {"stig_swarm_drone.host"}
# The node packages: a numpy core beside its nodes.
NODE_PACKAGES = ("stig_signal_world", "stig_swarm_drone", "stig_fire_sim", "stig_mission")
# Inside a package, the subpackages that may import each other, lowest first: each may import
# the ones before it. The contract: the model, the wire format, the node runtime. The bringup:
# the engine, the views, the spawner, then the studies and the measurements beside each other.
SUBPACKAGE_ORDER = {
    "stig_interfaces_py": [{"model"}, {"wire"}, {"runtime"}],
    "stig_bringup": [{"engine"}, {"views"}, {"spawner"}, {"studies", "performance"}],
}
# What only a node talks to: the ROS client library and message packages.
ROS_MODULES = ("rclpy", "builtin_interfaces", "rcl_interfaces")
# What the bringup extra adds, and what no node process may import.
BRINGUP_ONLY = {"matplotlib", "tqdm", "rosbags", "pyrvo", "scipy", "statsmodels"}
# The recording's reader, the animation and the live view (distribution and module names).
BRINGUP_ONLY |= {"mcap", "mcap-ros2-support", "mcap_ros2", "pillow", "PIL"}
BRINGUP_ONLY |= {"foxglove-sdk", "foxglove"}


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / "src" / package / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT / "src" / package).with_suffix("").parts)
            found[name.removesuffix(".__init__")] = path
    return found


def imports(path: Path, lazy: bool = True) -> set[str]:
    """Modules a file imports; with lazy False, only those imported at module level."""
    tree = ast.parse(path.read_text())
    nodes = ast.walk(tree) if lazy else tree.body
    names = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
    return names


def test_no_package_imports_one_above_it():
    upward = [
        (name, imported)
        for name, path in modules().items()
        for imported in imports(path)
        if (top := imported.split(".")[0]) in PACKAGES
        and top != name.split(".")[0]
        and top not in MAY_IMPORT[name.split(".")[0]]
    ]
    assert upward == []


def test_no_drone_module_but_the_host_process_imports_the_world():
    """The drones' nodes and cores never hold the world's code (the paper's
    drone learns nothing of the others); the process composes the shard."""
    seeing = {
        name
        for name, path in modules().items()
        if name.startswith("stig_swarm_drone")
        and any(imported.startswith("stig_signal_world") for imported in imports(path))
    }
    assert seeing == DRONE_MODULES_THAT_SEE_THE_WORLD


def reached(name: str, ours: dict[str, Path], seen: set[str] | None = None) -> set[str]:
    """Every module `name` imports at module level, through our modules too."""
    seen = set() if seen is None else seen
    for imported in imports(ours[name], lazy=False):
        if imported.split(".")[0] in PACKAGES:
            target = imported if imported in ours else imported.rsplit(".", 1)[0]
            if target not in seen:
                seen.add(target)
                reached(target, ours, seen)
        else:
            seen.add(imported)
    return seen


def is_ros(module: str) -> bool:
    top = module.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs")


def node_modules() -> set[str]:
    """The modules of the node packages that are nodes: *_node, and the
    processes' entry points ([project.scripts])."""
    entries = {target.split(":")[0] for target in PYPROJECT["project"]["scripts"].values()}
    return {
        name
        for name in modules()
        if name.split(".")[0] in NODE_PACKAGES and (name.endswith("_node") or name in entries)
    }


def below_the_nodes(name: str) -> bool:
    """The contract's model and every module of a node package that is not a node."""
    package = name.split(".")[0]
    if package == "stig_interfaces_py":
        return name.startswith("stig_interfaces_py.model")
    return package in NODE_PACKAGES and name not in node_modules()


def test_no_rclpy_below_the_nodes_not_even_through_our_other_modules():
    ours = modules()
    below = sorted(name for name in ours if below_the_nodes(name))
    assert "stig_signal_world.world" in below and "stig_signal_world.world_node" not in below
    assert "stig_swarm_drone.host" not in below  # the drone hosts' process
    reaching = {name: sorted(filter(is_ros, reached(name, ours))) for name in below}
    assert {name: ros for name, ros in reaching.items() if ros} == {}


def test_the_cores_take_only_the_model_of_the_contract():
    contract = {
        (name, imported)
        for name, path in modules().items()
        if below_the_nodes(name)
        for imported in imports(path)
        if imported.startswith("stig_interfaces_py")
        and not imported.startswith("stig_interfaces_py.model")
    }
    assert contract == set()


def test_subpackages_import_only_the_ones_below_them():
    upward = []
    for name, path in modules().items():
        package, *rest = name.split(".")
        order = SUBPACKAGE_ORDER.get(package)
        if order is None or len(rest) < 2:
            continue
        level = next(k for k, layer in enumerate(order) if rest[0] in layer)
        allowed = set().union(*order[: level + 1])
        for imported in imports(path):
            parts = imported.split(".")
            if parts[0] == package and len(parts) > 1 and parts[1] not in allowed:
                upward.append((name, imported))
    assert upward == []


def test_no_node_process_imports_what_only_the_bringup_extra_installs():
    # At module level: the ORCA baseline imports pyrvo when it is built, and
    # it runs only in the in-process engine, which is the bringup's.
    offending = [
        (name, imported)
        for name, path in modules().items()
        if not name.startswith("stig_bringup")
        for imported in imports(path, lazy=False)
        if imported.split(".")[0] in BRINGUP_ONLY
    ]
    assert offending == []
    base = {
        requirement.split(">")[0].split("=")[0]
        for requirement in PYPROJECT["project"]["dependencies"]
    }
    assert not base & BRINGUP_ONLY
    assert BRINGUP_ONLY >= {
        r.split(">")[0] for r in PYPROJECT["project"]["optional-dependencies"]["bringup"]
    }


def package_setup(package: str) -> configparser.ConfigParser:
    setup = configparser.ConfigParser()
    setup.read(ROOT / "src" / package / "setup.cfg")
    return setup


@pytest.mark.parametrize("package", PACKAGES)
def test_each_package_is_an_ament_python_package_of_the_projects_version(package):
    manifest = ElementTree.parse(ROOT / "src" / package / "package.xml").getroot()
    setup = package_setup(package)
    assert manifest.get("format") == "3" and manifest.findtext("name") == package
    assert manifest.findtext("export/build_type") == "ament_python"
    assert (
        manifest.findtext("version")
        == setup["metadata"]["version"]
        == PYPROJECT["project"]["version"]
    )
    assert (
        manifest.findtext("license")
        == setup["metadata"]["license"]
        == PYPROJECT["project"]["license"]
    )
    assert (ROOT / "src" / package / "resource" / package).exists()
    assert setup["install"]["install_scripts"] == f"$base/lib/{package}"  # where `ros2 run` looks
    depends = {e.text for e in manifest.iter("exec_depend")}
    assert {d for d in depends if d.startswith("stig_")} == MAY_IMPORT[package] - {package}


def test_pip_and_colcon_install_every_subpackage():
    for package in PACKAGES:
        tree = ROOT / "src" / package
        found = {
            ".".join(init.parent.relative_to(tree).parts) for init in tree.rglob("__init__.py")
        }
        listed = package_setup(package)["options"]["packages"].split()
        assert sorted(listed) == sorted(found), package
        assert set(found) <= set(PYPROJECT["tool"]["setuptools"]["packages"]), package


def test_ruff_sorts_our_packages_and_only_them_as_first_party():
    ruff = PYPROJECT["tool"]["ruff"]
    assert set(ruff["lint"]["isort"]["known-first-party"]) == set(PACKAGES)
    # A src entry would make ruff take every folder in it for a package (launch/ for `launch`).
    assert ruff["src"] == ["test"]


def test_ros2_run_names_the_same_entry_points_as_pip():
    colcon = set()
    for package in PACKAGES:
        setup = package_setup(package)
        if setup.has_option("options.entry_points", "console_scripts"):
            colcon |= {
                line.split("=")[1].strip()
                for line in setup["options.entry_points"]["console_scripts"].strip().splitlines()
            }
    assert colcon == set(PYPROJECT["project"]["scripts"].values())
