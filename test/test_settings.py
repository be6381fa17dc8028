# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
core.settings: a configuration declared once, as typed dataclass fields.

Each node's parameters and each controller's gains are such fields; the ROS
layer declares them from :func:`settings_of` and reads them back through
:func:`from_values`, so what a node is given is typed and checked.
"""

from dataclasses import dataclass, FrozenInstanceError, replace

import pytest

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import from_values, setting, settings_of
from unicycle_tracking.core.control.controllers import CONTROLLERS
from unicycle_tracking.core.loop import loop_config
from unicycle_tracking.nodes import (
    fleet, fleet_simulator, recorder, reference_publisher, stack, tracking_controller,
    unicycle_simulator)


@dataclass(frozen=True)
class Base:
    """A base configuration."""

    rate_hz: float = setting(100.0, 'rate (Hz)', validation.bounded(0.0, 1e3, low_open=True))


@dataclass(frozen=True)
class Example(Base):
    """A configuration with an array, a live flag and a field that is not a setting."""

    origin: list[float] = setting([0.0, 0.0], 'origin (m)', validation.bounded_array(2, -9, 9))
    verbose: bool = setting(False, 'say more', validation.boolean, live=True)
    note: str = 'not a setting'


def test_settings_list_the_fields_in_order_with_their_metadata():
    items = settings_of(Example)
    assert [i.name for i in items] == ['rate_hz', 'origin', 'verbose']  # base class first
    assert items[1].default == [0.0, 0.0] and items[1].description == 'origin (m)'
    assert [i.live for i in items] == [False, False, True]
    assert [i.name for i in settings_of(Example, 'robot.')] == [
        'robot.rate_hz', 'robot.origin', 'robot.verbose']


def test_from_values_checks_normalises_and_types():
    config = from_values(Example, {'rate_hz': 50, 'origin': (1, 2), 'verbose': True})
    assert config == Example(rate_hz=50.0, origin=[1.0, 2.0], verbose=True)
    assert isinstance(config.rate_hz, float)  # 50 in a parameter file is 50.0
    with pytest.raises(FrozenInstanceError):
        config.rate_hz = 1.0
    assert replace(config, verbose=False).verbose is False


def test_a_list_default_is_not_shared_between_instances():
    first, second = Example(), Example()
    first.origin.append(3.0)
    assert second.origin == [0.0, 0.0] and settings_of(Example)[1].default == [0.0, 0.0]


@pytest.mark.parametrize('values, message', [
    ({'rate_hz': 0.0, 'origin': [0, 0], 'verbose': False},
     "parameter 'rate_hz': got 0.0, allowed: a number in (0, 1000]"),
    ({'rate_hz': 1.0, 'origin': (0.0, 10.0), 'verbose': False},
     "parameter 'origin': got [0.0, 10.0], allowed: an array of 2 numbers in [-9, 9]"),
    ({'rate_hz': 1.0, 'origin': [0, 0], 'verbose': 'yes'},
     "parameter 'verbose': got 'yes', allowed: true or false"),
])
def test_a_bad_value_is_one_line_naming_the_parameter(values, message):
    with pytest.raises(ValueError) as error:
        from_values(Example, values)
    assert str(error.value) == message


def test_gains_are_settings_of_the_same_kind_under_the_controller_name():
    values = loop_config.default_values()
    values['kanayama.k_x'] = 3.0
    config = loop_config.tracking_config(values)
    assert config.laws['kanayama'].k_x == 3.0 and set(config.laws) == set(CONTROLLERS)
    gains = {item.name for item in loop_config.GAIN_SETTINGS}
    assert 'kanayama.k_x' in gains and all(item.live for item in loop_config.GAIN_SETTINGS)
    values['ramsete.zeta'] = 1.0  # an open bound, as the descriptor says
    with pytest.raises(ValueError) as error:
        loop_config.tracking_config(values)
    assert str(error.value) == "parameter 'ramsete.zeta': got 1.0, allowed: a number in (0, 1)"


@pytest.mark.parametrize('module', [
    fleet, fleet_simulator, recorder, reference_publisher, stack, tracking_controller,
    unicycle_simulator], ids=lambda m: m.__name__.rsplit('.', 1)[1])
def test_every_executable_declares_each_parameter_once_with_a_valid_default(module):
    names = [item.name for item in module.SETTINGS]
    assert len(names) == len(set(names))
    for item in module.SETTINGS:
        item.check(item.default)  # raises if a default is not allowed by its own check
        assert item.description
