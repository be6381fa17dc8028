# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
A law is registered by being a file of core/control/controllers/: nothing else to edit.

The package imports every module of its folders; a law written into a
temporary folder added to the package's ``__path__`` is found by the same
discovery, constructible by name and declares its gains as ``<name>.<gain>``
settings, and is gone again once the folder is.
"""

import contextlib
import importlib
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

from unicycle_tracking.core.config.settings import settings_of
from unicycle_tracking.core.control import controllers
from unicycle_tracking.core.control.controllers import CONTROLLERS, make_controller
from unicycle_tracking.core.control.controllers.kanayama import KanayamaController
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / 'unicycle_tracking' / 'core' / 'control' / 'controllers'

FIFTH_LAW = '''
    """A fifth law, for the test: the reference input plus heading and along-track terms."""

    import dataclasses
    import math
    from typing import Any

    from unicycle_tracking.core.control.controllers.base import Controller, gain, register
    from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput


    @register
    @dataclasses.dataclass(frozen=True)
    class HeadingController(Controller):
        """Omega = Omega_d + k_heading sin(theta_d - theta), v = v_d + k_along e_x."""

        name = 'heading_only'
        k_heading: float = gain(1.5, 'k_heading (1/s), heading gain')
        k_along: float = gain(0.5, 'k_along (1/s), along-track gain', at_most=10.0)

        def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                    m: Any = math) -> UnicycleInput:
            dx, dy = reference.x - state.x, reference.y - state.y
            along = m.cos(state.theta) * dx + m.sin(state.theta) * dy
            return UnicycleInput(
                reference_input.omega + self.k_heading * m.sin(reference.theta - state.theta),
                reference_input.v + self.k_along * along)
'''

SECOND_KANAYAMA = '''
    import dataclasses

    from unicycle_tracking.core.control.controllers.kanayama import KanayamaController
    from unicycle_tracking.core.control.controllers.base import register


    @register
    @dataclasses.dataclass(frozen=True)
    class CopiedController(KanayamaController):
        """A copy of kanayama.py whose name was not changed."""

        name = 'kanayama'
'''


@contextlib.contextmanager
def law_folder(folder, **modules):
    """Add ``folder``, holding ``modules`` (name: source), to the package; undo it all after."""
    before = dict(CONTROLLERS)
    for name, source in modules.items():
        (folder / f'{name}.py').write_text(textwrap.dedent(source))
    importlib.invalidate_caches()  # files written since the interpreter started
    controllers.__path__.append(str(folder))
    try:
        yield
    finally:
        controllers.__path__.remove(str(folder))
        for name in modules:
            sys.modules.pop(f'{controllers.__name__}.{name}', None)
            if hasattr(controllers, name):
                delattr(controllers, name)
        CONTROLLERS.clear()
        CONTROLLERS.update(before)


def test_a_fifth_law_is_one_file_in_the_folder(tmp_path):
    before = dict(CONTROLLERS)
    assert 'heading_only' not in CONTROLLERS
    with law_folder(tmp_path, fifth_law=FIFTH_LAW):
        assert 'fifth_law' in controllers.discover_laws()
        law = CONTROLLERS['heading_only']
        assert law.__module__ == f'{controllers.__name__}.fifth_law'
        assert set(CONTROLLERS) == set(before) | {'heading_only'}  # the others are all kept

        # its gains are settings under its name, as the node declares its parameters
        items = settings_of(law, 'heading_only.')
        assert [(i.name, i.default, i.live) for i in items] == [
            ('heading_only.k_heading', 1.5, True), ('heading_only.k_along', 0.5, True)]
        assert [i.description for i in items] == [
            'k_heading (1/s), heading gain', 'k_along (1/s), along-track gain']
        assert items[1].check(10.0) == 10.0
        with pytest.raises(ValueError, match=r'allowed: a number in \(0, 10\]'):
            items[1].check(10.5)

        # built by name, its gains checked as every law's; the law it is
        reference, u_d = Pose(1.0, -2.0, 0.4), UnicycleInput(0.3, 2.5)
        controller = make_controller('heading_only', k_heading=2.0)
        assert controller.command(reference, reference, u_d) == pytest.approx(u_d)
        turned = controller.command(Pose(1.0, -2.0, 0.0), reference, u_d)
        assert turned.omega == pytest.approx(0.3 + 2.0 * 0.389418342)
        with pytest.raises(ValueError, match="parameter 'heading_only.k_heading': got -1.0"):
            make_controller('heading_only', k_heading=-1.0)
        with pytest.raises(ValueError, match=r"unknown gains \['k_x'\]"):
            make_controller('heading_only', k_x=1.0)

        # discovering again imports nothing twice and registers nothing twice
        assert controllers.discover_laws().count('fifth_law') == 1
        assert CONTROLLERS['heading_only'] is law
    assert CONTROLLERS == before  # gone with its folder: no other test sees it
    with pytest.raises(ValueError, match="controller: got 'heading_only'"):
        make_controller('heading_only')


def test_a_second_file_with_a_name_already_taken_is_refused(tmp_path):
    with law_folder(tmp_path, second_kanayama=SECOND_KANAYAMA):
        with pytest.raises(ValueError, match=(
                r"controller name 'kanayama' of .*second_kanayama\.CopiedController is taken "
                r'by .*\.kanayama\.KanayamaController')):
            controllers.discover_laws()
        assert CONTROLLERS['kanayama'] is KanayamaController


def test_every_module_of_the_folder_is_a_law_registered_in_the_order_of_the_files():
    program = ('from unicycle_tracking.core.control.controllers import CONTROLLERS\n'
               'for name, cls in CONTROLLERS.items():\n'
               '    print(name, cls.__module__.rsplit(".", 1)[1])\n')
    done = subprocess.run([sys.executable, '-c', program], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=True)
    modules = [line.split()[1] for line in done.stdout.splitlines()]  # as a fresh start sees it
    files = sorted(p.stem for p in FOLDER.glob('*.py') if p.stem not in ('__init__', 'base'))
    assert list(dict.fromkeys(modules)) == files  # a file may hold more than one law
    assert [line.split()[0] for line in done.stdout.splitlines()] == list(CONTROLLERS)
