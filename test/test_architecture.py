"""The layering holds: packages import only the packages below them, pure cores import no ROS,
nothing imports in a loop, every package.xml declares what its modules import, and no source
module outgrows 300 lines."""

import ast
import pathlib
import subprocess
import sys
from xml.etree import ElementTree

import pytest

SRC = pathlib.Path(__file__).resolve().parents[1] / 'src'
PACKAGES = ('hexa_common', 'hexa_dynamics', 'hexa_control', 'hexa_bench')
# The physics and control cores and the study: pure Python + numpy/scipy (+ matplotlib for the figures).
PURE = ('hexa_common.core', 'hexa_dynamics.physics', 'hexa_dynamics.description', 'hexa_control.control',
        'hexa_bench.study')
ROS_PACKAGES = {'rclpy', 'rcl_interfaces', 'ament_index_python', 'builtin_interfaces', 'std_srvs'}
PYTHON_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib'}
ADAPTERS = ('hexa_common.ros', 'hexa_dynamics.ros', 'hexa_dynamics.node', 'hexa_control.node', 'hexa_bench.recording',
            'hexa_bench.testing', 'hexa_bench.bringup')
# No rosdep key we rely on: pinned in requirements.txt, and the package.xml says so.
PIP_ONLY = {'rosbags', 'mcap', 'dask', 'distributed'}
# Which packages each may import: the simulator and the controller are siblings on the shared
# package, and the bench (bring-up, recording, the study) sits on all three (README, "Layout").
BELOW = {'hexa_common': set(), 'hexa_dynamics': {'hexa_common'}, 'hexa_control': {'hexa_common'},
         'hexa_bench': {'hexa_common', 'hexa_dynamics', 'hexa_control'}}
# Needed without an import: the bring-up starts these packages' executables and reads their share/.
RUNS = {'hexa_bench': {'hexa_control', 'hexa_dynamics'}}


def _modules():
    """(dotted name, path) of every source module of the three packages, tests aside."""
    for package in PACKAGES:
        root = SRC / package
        for path in sorted((root / package).rglob('*.py')):
            parts = path.relative_to(root).with_suffix('').parts
            yield '.'.join(parts[:-1] if parts[-1] == '__init__' else parts), path


MODULES = dict(_modules())


def _imports(path: pathlib.Path) -> set[str]:
    """Every absolute module a file imports, anywhere in it (function-level imports too)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
            found.update(f'{node.module}.{alias.name}' for alias in node.names
                         if f'{node.module}.{alias.name}' in MODULES)
    return found


def _is_ros(module: str) -> bool:
    top = module.split('.', maxsplit=1)[0]
    return top in ROS_PACKAGES or top.endswith('_msgs') or top.endswith('_srvs')


@pytest.mark.parametrize('core', PURE)
def test_pure_cores_import_nothing_of_ros_or_of_the_adapters(core):
    offenders = {}
    for name, path in MODULES.items():
        if name == core or name.startswith(core + '.'):
            bad = sorted(m for m in _imports(path)
                         if _is_ros(m) or any(m == a or m.startswith(a + '.') for a in ADAPTERS))
            if bad:
                offenders[name] = bad
    assert not offenders, f'pure modules importing ROS or adapter code: {offenders}'


def test_importing_every_pure_module_loads_no_rclpy():
    """The same, transitively, as Python really imports them."""
    names = [n for n in MODULES if any(n == c or n.startswith(c + '.') for c in PURE)]
    script = ('import importlib, sys\n'
              f'for name in {names!r}: importlib.import_module(name)\n'
              'print(sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rcl_interfaces") '
              'or m.split(".")[0].endswith("_msgs")))')
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=120,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == '[]', f'{len(names)} pure modules pulled in: {result.stdout}'


def _package_of(module: str) -> str | None:
    top = module.split('.', maxsplit=1)[0]
    return top if top in PACKAGES else None


@pytest.mark.parametrize('tree', ['src', 'test'])
def test_packages_import_only_the_packages_below_them(tree):
    """Modules and each package's own tests: hexa_control installs, and is tested, without the simulator."""
    tests = [(f'{package}.test.{path.stem}', path) for package in PACKAGES
             for path in sorted((SRC / package / 'test').glob('*.py'))]
    paths = MODULES.items() if tree == 'src' else tests
    offenders = {}
    for name, path in paths:
        package = _package_of(name)
        bad = sorted(m for m in _imports(path) if (other := _package_of(m)) not in (None, package)
                     and other not in BELOW[package])
        if bad:
            offenders[name] = bad
    assert not offenders, f'imports of a package that is not below: {offenders}'


def test_bring_up_runs_on_no_test_tool():
    """The test tools build on bring-up's client code, not the other way round."""
    offenders = {name: sorted(m for m in _imports(path) if m.startswith('hexa_bench.testing'))
                 for name, path in MODULES.items() if name.startswith('hexa_bench.bringup')}
    assert not {k: v for k, v in offenders.items() if v}


def test_no_module_loads_code_it_finds_in_the_ament_index():
    """The ament index gives packages and data; which code runs is what a module imports, so that
    the import graph above is the whole story (the parameter registry is names, not classes)."""
    offenders = [name for name, path in MODULES.items()
                 if {'importlib', 'ament_index_python.resources'} <= _imports(path)
                 or ('import_module' in path.read_text() and 'ament_index' in path.read_text())]
    assert offenders == []


def test_no_module_imports_itself_through_a_loop():
    graph = {name: {m for m in _imports(path) if m in MODULES and m != name} for name, path in MODULES.items()}
    state: dict[str, int] = {}  # 1 on the current path, 2 done

    def visit(name, path):
        state[name] = 1
        for child in sorted(graph[name]):
            if state.get(child) == 1:
                raise AssertionError('import loop: ' + ' -> '.join([*path, name, child]))
            if child not in state:
                visit(child, [*path, name])
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [])


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_declares_every_import(package):
    manifest = ElementTree.parse(SRC / package / 'package.xml').getroot()
    declared = {e.text for e in manifest if e.tag in ('depend', 'exec_depend')}
    needed = set(RUNS.get(package, ()))
    for name, path in MODULES.items():
        if not name.startswith(package):
            continue
        for module in _imports(path):
            top = module.split('.')[0]
            # <package>_<name>: the package's own extension module (hexa_dynamics_rk4), built by its setup.py
            if top in sys.stdlib_module_names or top in (package, '__future__') or top.startswith(package + '_'):
                continue
            if top in PIP_ONLY:
                assert top in (SRC / package / 'package.xml').read_text(), f'{package}: say where {top} comes from'
                assert top in (SRC.parent / 'requirements.txt').read_text()
                continue
            needed.add(PYTHON_KEYS.get(top, top))
    missing = sorted(needed - declared)
    assert not missing, f'{package}/package.xml lacks <exec_depend> for {missing}'
    unused = sorted(d for d in declared - needed if not d.startswith('ros-'))
    assert not unused, f'{package}/package.xml declares {unused}, which no module imports'


@pytest.mark.parametrize('package', [p for p in PACKAGES if (SRC / p / 'resource' / 'parameter_names').is_dir()])
def test_each_package_registers_exactly_the_parameter_names_its_nodes_declare(package):
    """The ament index entry that lets any node tell a typo from another node's key is complete."""
    import importlib

    from hexa_common.core.parameter_spec import parameter_fields
    from hexa_common.ros.params_files import registered_names

    registered = registered_names((SRC / package / 'resource' / 'parameter_names' / package).read_text())
    declared = set()
    for module, path in MODULES.items():
        if not module.startswith(f'{package}.'):
            continue
        for call in ast.walk(ast.parse(path.read_text())):
            if isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'DataclassParameters':
                loaded = importlib.import_module(module)
                for element in call.args[1].elts:
                    declared.update(f.name for f in parameter_fields(getattr(loaded, element.id)))
    expected = ''.join(f'{name}\n' for name in sorted(declared))
    assert declared and registered == sorted(declared), f'resource/parameter_names/{package} should list:\n{expected}'


def test_no_source_module_is_over_300_lines():
    """A module past 300 lines holds more than one job: split it before it grows (#12)."""
    long = {name: count for name, path in MODULES.items() if (count := len(path.read_text().splitlines())) > 300}
    assert long == {}


def test_reading_the_parameter_registry_loads_nothing_of_the_other_packages():
    """Every node reads the registry, to tell a typo from another node's key: names, so that no node loads
    another package's code (a registration by class in controller_host's module once cost every node 38 MB)."""
    script = ('import sys\n'
              'from hexa_common.ros.params_files import suite_parameter_names\n'
              'assert suite_parameter_names()\n'
              'print(sorted(m for m in sys.modules\n'
              '             if m.split(".")[0] in ("hexa_dynamics", "hexa_control", "hexa_bench")\n'
              '             or m.endswith(("_node", "_host")) or m.startswith("scipy.optimize")))')
    result = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == '[]', f'reading the parameter registry imported {result.stdout}'
