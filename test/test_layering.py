# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The core and the bag library import without ROS: rclpy made unimportable."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_core_and_bag_never_import_rclpy():
    modules = sorted(
        '.'.join(p.relative_to(ROOT).with_suffix('').parts)
        for folder in ('unicycle_tracking/core', 'unicycle_tracking/bag',
                       'unicycle_tracking/study')
        for p in (ROOT / folder).rglob('*.py') if p.name != '__init__.py')
    program = ('import sys\n'
               "for name in ('rclpy', 'rosidl_runtime_py', 'ament_index_python'):\n"
               '    sys.modules[name] = None  # any import of them raises ImportError\n'
               f'for module in {modules!r}:\n'
               '    __import__(module)\n')
    done = subprocess.run([sys.executable, '-c', program], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert len(modules) > 15


# Each layer imports only from itself and the layers before it: the core's sub-packages in
# the order they build on each other, then the bag library, the ROS layer, the nodes, the
# offline study (which nothing that runs on a robot imports), and the programs on top.
LAYERS = ['core.geometry', 'core.config', 'core.trajectory', 'core.control', 'core.loop',
          'core.sim', 'bag', 'ros', 'nodes', 'study', '']


def layer_of(module):
    """Return the index in LAYERS of a module's layer ('' for the top-level programs)."""
    if module == 'unicycle_tracking':
        return -1  # the package root: only the exception root, below every layer
    rest = module.split('.', 1)[1]
    for index, name in enumerate(LAYERS[:-1]):
        if rest == name or rest.startswith(name + '.'):
            return index
    return len(LAYERS) - 1


def test_every_import_goes_down_the_layers():
    import re
    wrong = []
    for path in sorted((ROOT / 'unicycle_tracking').rglob('*.py')):
        module = '.'.join(path.relative_to(ROOT).with_suffix('').parts)
        module = module.removesuffix('.__init__')
        if module == 'unicycle_tracking':
            continue
        for imported in re.findall(r'^\s*(?:from|import) (unicycle_tracking[\w.]*)',
                                   path.read_text(), re.M):
            if layer_of(imported) > layer_of(module):
                wrong.append(f'{module} imports {imported}')
    assert wrong == []
    assert all(layer_of(f'unicycle_tracking.{name}.x') == i for i, name in enumerate(LAYERS[:-1]))


def test_the_core_root_holds_only_its_sub_packages():
    core = ROOT / 'unicycle_tracking' / 'core'
    assert sorted(p.name for p in core.glob('*.py')) == ['__init__.py']
    assert {p.name for p in core.iterdir() if p.is_dir() and p.name != '__pycache__'} == {
        name.split('.')[1] for name in LAYERS if name.startswith('core.')}


def test_every_exception_of_the_package_has_one_root():
    import unicycle_tracking
    from unicycle_tracking.bag.errors import BagError, BagExists
    from unicycle_tracking.experiment import RunFailed
    from unicycle_tracking.ros.conversions import BadMessage
    from unicycle_tracking.ros.launch_arguments import LaunchArgumentError
    from unicycle_tracking.ros.parameters import ParameterError
    from unicycle_tracking.ros.runner import StartupError
    for error, second in ((BagError, None), (BagExists, FileExistsError),
                          (RunFailed, RuntimeError), (BadMessage, ValueError),
                          (ParameterError, ValueError), (StartupError, None),
                          (LaunchArgumentError, ValueError)):
        assert issubclass(error, unicycle_tracking.Error), error
        assert second is None or issubclass(error, second), error
