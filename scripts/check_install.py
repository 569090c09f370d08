#!/usr/bin/env python3
"""Checks a colcon install tree of the darling_grasp package as `ros2 run` and
`ros2 launch` would use it, without launch or launch_ros (not on PyPI):

- the ament index lists darling_grasp, and its prefix holds
  lib/darling_grasp/{feasibility_node,gripper_sim_node} (what `ros2 run` runs)
  and share/darling_grasp/{package.xml,urdf/parallel_jaw_gripper.urdf};
- every launch file in share/darling_grasp/launch parses (ast), defines
  generate_launch_description, and every executable of a launch_ros Node
  action, every parameter file and every URDF it names exists in the tree.

    check_install.py INSTALL_PREFIX   (the workspace's install/ or install/darling_grasp)
"""

import ast
import os
import sys
from pathlib import Path

PACKAGE = "darling_grasp"
EXECUTABLES = {"feasibility_node", "gripper_sim_node"}


def package_prefix(install):
    os.environ["AMENT_PREFIX_PATH"] = os.pathsep.join(
        [str(install / PACKAGE), str(install), os.environ.get("AMENT_PREFIX_PATH", "")])
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    return Path(get_package_prefix(PACKAGE)), Path(get_package_share_directory(PACKAGE))


def kwarg(call, name):
    for k in call.keywords:
        if k.arg == name and isinstance(k.value, ast.Constant):
            return k.value.value
    return None


def string_constants(tree):
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def check_launch_file(path, prefix, share):
    problems = []
    tree = ast.parse(path.read_text(), filename=str(path))
    if not any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description" for n in tree.body):
        problems.append(f"{path.name}: no generate_launch_description()")
    nodes = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
             and getattr(n.func, "id", getattr(n.func, "attr", None)) == "Node"]
    if not nodes:
        problems.append(f"{path.name}: no launch_ros Node action")
    for call in nodes:
        package, executable = kwarg(call, "package"), kwarg(call, "executable")
        if package != PACKAGE:
            problems.append(f"{path.name}: Node of package {package!r}")
        if not (prefix / "lib" / PACKAGE / str(executable)).is_file():
            problems.append(f"{path.name}: executable {executable!r} is not in {prefix / 'lib' / PACKAGE}")
    named = 0
    strings = string_constants(tree)
    for i, s in enumerate(strings):
        # FindPackageShare(...) joined with "config", "demo.yaml": the directory
        # constant is followed by the file name.
        if s in ("config", "urdf", "launch") and i + 1 < len(strings):
            target = share / s / strings[i + 1]
            named += 1
            if not target.is_file():
                problems.append(f"{path.name}: names {s}/{strings[i + 1]}, missing at {target}")
        elif s.endswith((".yaml", ".urdf")) and "/" not in s and not (share / "config" / s).exists() \
                and not (share / "urdf" / s).exists():
            problems.append(f"{path.name}: names {s}, not in share/{PACKAGE}/config or urdf")
    if named == 0:
        problems.append(f"{path.name}: names no parameter file")
    return problems


def main(install):
    install = Path(install).resolve()
    prefix, share = package_prefix(install)
    problems = []
    for exe in sorted(EXECUTABLES):
        p = prefix / "lib" / PACKAGE / exe
        if not (p.is_file() and os.access(p, os.X_OK)):
            problems.append(f"missing executable {p}")
    for rel in ["package.xml", "urdf/parallel_jaw_gripper.urdf", "config/demo.yaml", "config/feasibility.yaml"]:
        if not (share / rel).is_file():
            problems.append(f"missing {share / rel}")
    index = prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE
    if not index.is_file():
        problems.append(f"missing ament index entry {index}")
    launches = sorted((share / "launch").glob("*.launch.py"))
    if {p.name for p in launches} != {"demo.launch.py", "feasibility.launch.py"}:
        problems.append(f"launch files: {[p.name for p in launches]}")
    for launch in launches:
        problems += check_launch_file(launch, prefix, share)
    for p in problems:
        print(f"check_install: {p}", file=sys.stderr)
    if problems:
        return 1
    print(f"check_install: {PACKAGE} at {prefix}: 2 executables, {len(launches)} launch files checked")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
