# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
package.xml resolves as ``rosdep install --from-paths src --ignore-src`` would on Jazzy.

Against the snapshot of ros/rosdistro in ``../shared/rosdistro`` (its README
gives the rule): a key resolves when it is a top-level key of
``rosdep/base.yaml`` or ``rosdep/python.yaml`` with an entry for Ubuntu (for
Noble, where the entry is by release), or a package released into Jazzy
(``jazzy/distribution.yaml``). And every library the installed code imports
is covered by a declared key, so a ROS user's machine has what runs.
"""

import ast
from functools import lru_cache
import os
from pathlib import Path
import sys
import xml.etree.ElementTree as ElementTree

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
ROSDISTRO = Path(os.environ.get('ROSDISTRO_SNAPSHOT', ROOT.parent / 'shared' / 'rosdistro'))
if not ROSDISTRO.is_dir():
    # CI always has the snapshot beside the clone: there its absence is a failure.
    if os.environ.get('CI'):
        raise RuntimeError(f'no rosdistro snapshot at {ROSDISTRO}')
    pytest.skip(f'no rosdistro snapshot at {ROSDISTRO} (set ROSDISTRO_SNAPSHOT)',
                allow_module_level=True)
UBUNTU_RELEASE = 'noble'  # Jazzy's Ubuntu (distribution.yaml release_platforms)
# import name -> the key that installs it (ROS packages import under their own name)
PYTHON_KEYS = {'numpy': 'python3-numpy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip',
               'mcap': 'mcap-ros2-support',  # a pip dependency of mcap-ros2-support
               'mcap_ros2': 'mcap-ros2-support', 'pytest': 'python3-pytest',
               'tf2_ros': 'tf2_ros_py', 'pybullet': 'python3-pybullet-pip',
               'pybullet_data': 'python3-pybullet-pip'}
DEPEND_TAGS = ('depend', 'build_depend', 'buildtool_depend', 'exec_depend', 'test_depend',
               'build_export_depend')


@lru_cache(maxsize=None)
def rosdep_keys():
    keys = {}
    for name in ('base.yaml', 'python.yaml'):
        keys.update(yaml.safe_load((ROSDISTRO / 'rosdep' / name).read_text()))
    return keys


@lru_cache(maxsize=None)
def jazzy_packages():
    distribution = yaml.safe_load((ROSDISTRO / 'jazzy' / 'distribution.yaml').read_text())
    released = set()
    for repository, entry in distribution['repositories'].items():
        release = entry.get('release')
        if release and release.get('version'):
            released.update(release.get('packages', [repository]))
    return released


def resolves(key):
    """Return why ``key`` resolves on Jazzy / Ubuntu Noble, or None."""
    if key in jazzy_packages():
        return 'released into jazzy'
    rule = rosdep_keys().get(key)
    ubuntu = rule.get('ubuntu') if isinstance(rule, dict) else None
    if isinstance(ubuntu, dict) and not set(ubuntu) & {'pip', 'apt', 'packages', 'source'}:
        ubuntu = ubuntu.get(UBUNTU_RELEASE, ubuntu.get('*'))  # by release
    return f'rosdep: ubuntu {ubuntu}' if ubuntu else None


def declared(tags=DEPEND_TAGS):
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def imported_modules(paths):
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - {'unicycle_tracking', '__future__'}


def key_of(module):
    return PYTHON_KEYS.get(module, module)


def test_the_snapshot_is_there():
    assert 'rclpy' in jazzy_packages() and 'python3-numpy' in rosdep_keys()


@pytest.mark.parametrize('key', sorted(declared()))
def test_every_declared_key_resolves(key):
    assert resolves(key), f'{key} is neither a rosdep key for ubuntu nor a jazzy package'


def test_keys_that_do_not_resolve_are_told_apart():
    for key in ('python3-mcap-pip', 'python3-zstandard', 'not-a-package'):
        assert resolves(key) is None, key


def test_what_the_installed_code_imports_is_declared():
    code = [*(ROOT / 'unicycle_tracking').rglob('*.py'), *(ROOT / 'launch').glob('*.py')]
    exec_keys = declared(('depend', 'exec_depend'))
    missing = {m: key_of(m) for m in imported_modules(code) if key_of(m) not in exec_keys}
    assert not missing, f'imported but not declared as exec_depend: {missing}'


def test_what_the_tests_import_is_declared():
    tests = list((ROOT / 'test').glob('*.py'))
    local = {p.stem for p in tests} | {'benchmarks'}
    keys = declared()
    missing = {m: key_of(m) for m in imported_modules(tests) - local if key_of(m) not in keys}
    assert not missing, f'imported by the tests but not declared: {missing}'
