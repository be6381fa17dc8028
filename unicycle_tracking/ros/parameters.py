# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Parameters declared from typed settings, with descriptors, checked at start and live.

A node's configuration is a frozen dataclass of :mod:`core.settings`
fields: each field is one parameter (name, default and type, description,
check, live). :func:`declare` declares them with descriptors (``ros2 param
describe`` shows the description and what is allowed) and returns the
configuration, checked: the first bad value raises :class:`ParameterError`,
which the runner prints as one line and exits 2. Live settings may be
changed with ``ros2 param set``, through the same checks
(:func:`live_update_callback`); the others are read-only -- except on a
lifecycle node, which reads them at configure: there they may be set while
the node is unconfigured, through the same checks, and are refused with the
reason once it is configured (:func:`configure_time_callback`), so a bad
file is fixed with ``ros2 param set`` and a new configure, no restart.

rclpy ignores a ``-p`` or parameter-file value for a name no node declares,
so a misspelt gain (``-p k_omga:=2.0``) would run with the default and say
nothing. :func:`unknown_parameters` finds such names for the runner to warn
about. A warning, not a refusal: a ``-p`` value reaches every node of the
process and a file's ``/**`` section every node that reads the file, so a
name meant for another of the package's nodes (``controller`` reaching the
reference publisher) is no mistake; only a name that no node of the package
declares is.
"""

from __future__ import annotations

import difflib
from typing import Any, Callable, Collection, Iterable, Sequence

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from unicycle_tracking import Error
from unicycle_tracking.core.config.settings import (
    checked_value, Config, from_values, Setting, settings_of)

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


class ParameterError(Error, ValueError):
    """A parameter value that cannot be used; the message is one line."""


def descriptor(item: Setting, lifecycle: bool = False) -> ParameterDescriptor:
    """Return the descriptor ``ros2 param describe`` shows (``lifecycle``: read at configure)."""
    if isinstance(item.default, (list, tuple)) and all(
            isinstance(entry, str) for entry in item.default):
        kind = ParameterType.PARAMETER_STRING_ARRAY
    elif isinstance(item.default, (list, tuple)):
        kind = ParameterType.PARAMETER_DOUBLE_ARRAY
    else:
        kind = _TYPES[type(item.default)]
    # Declared dynamically typed so that `1` is as good as `1.0` in a
    # parameter file and a wrong type gets the same one-line complaint as a
    # wrong value: the check enforces the type.
    return ParameterDescriptor(
        name=item.name, type=kind, description=item.description,
        additional_constraints=allowed(item), read_only=not (item.live or lifecycle),
        dynamic_typing=True)


def allowed(item: Setting) -> str:
    """Return what a setting allows, as its check words it ('allowed: ...')."""
    try:
        item.check(object())
    except ValueError as error:
        return str(error)
    return ''


def declare(node: Node, cls: type[Config]) -> Config:
    """Declare the settings of ``cls`` on ``node``; return the configuration, checked."""
    declare_only(node, settings_of(cls))
    return read_config(node, cls)


def declare_only(node: Node, settings: Iterable[Setting], lifecycle: bool = False) -> None:
    """Declare settings on ``node`` (``lifecycle``: it reads them at configure)."""
    for item in settings:
        try:
            node.declare_parameter(item.name, item.default, descriptor(item, lifecycle))
        except ParameterException as error:
            raise ParameterError(f"parameter '{item.name}': {error}") from None


def read_config(node: Node, cls: type[Config]) -> Config:
    """Return the configuration of declared settings (:func:`read_declared`, then typed)."""
    return from_values(cls, read_declared(node, settings_of(cls)))


def read_declared(node: Node, settings: Iterable[Setting]) -> dict[str, Any]:
    """Return the checked values of declared settings by name; ParameterError on a bad one."""
    return {item.name: read(item, node.get_parameter(item.name).value) for item in settings}


def read(item: Setting, value: Any) -> Any:
    """Check one value against its setting; ParameterError on failure."""
    try:
        return checked_value(item, value)
    except ValueError as error:
        raise ParameterError(str(error)) from None


def unknown_parameters(nodes: Sequence[Node],
                       package_names: Callable[[], Collection[str]]) -> list[str]:
    """
    Return one line for each parameter given to ``nodes`` that nobody declares.

    Given: the overrides rclpy resolved for each node from ``-p`` and
    parameter files (the node's ``_parameter_overrides``, which rclpy keeps
    for ``declare_parameter`` to read; it has no public accessor). Declared:
    by one of ``nodes`` or by any node of the package (``package_names``).
    ``qos_overrides.*`` names are ROS's own, declared only for a publisher
    that allows them, and are left alone. Each line names the closest
    declared name, if one is close.
    """
    declared: set[str] = set()
    for node in nodes:
        declared.update(node.list_parameters([], 0).names)  # depth 0: every name
    given = sorted({name for node in nodes for name in node._parameter_overrides}
                   - declared)
    if given:  # only then: the package's names import every node module (slow)
        declared.update(package_names())
    lines = []
    for name in given:
        if name in declared or name.startswith('qos_overrides.'):
            continue
        close = closest_name(name, declared)
        hint = f" (did you mean '{close}'?)" if close else ''
        lines.append(f"parameter '{name}' is not a parameter of any node here: ignored{hint}")
    return lines


def closest_name(name: str, declared: Collection[str]) -> str | None:
    """
    Return the declared name ``name`` most likely misspells, if any is close.

    A gain is declared under its law's name (``spatial.k_omega``): ``k_omega``
    or ``k_omga`` is compared with the part after the dot as well.
    """
    by_spelling: dict[str, str] = {}
    for full in sorted(declared):
        by_spelling.setdefault(full, full)
        by_spelling.setdefault(full.rpartition('.')[2], full)
    close = difflib.get_close_matches(name, by_spelling, n=1)
    return by_spelling[close[0]] if close else None


def live_update_callback(settings: Sequence[Setting], current: dict[str, Any],
                         apply: Callable[[dict[str, Any]], None]
                         ) -> Callable[[list[Parameter]], SetParametersResult]:
    """
    Build an on-set-parameters callback.

    It checks each changed value, then calls ``apply`` with all values as
    they would be; ``apply`` raises ValueError to refuse the whole change
    (the old values stay in force) or takes the new configuration.
    """
    by_name = {item.name: item for item in settings if item.live}

    def callback(parameters: list[Parameter]) -> SetParametersResult:
        candidate = dict(current)
        for parameter in parameters:
            item = by_name.get(parameter.name)
            if item is None:
                continue  # e.g. use_sim_time (rclpy's), or read at configure (not live)
            try:
                candidate[item.name] = read(item, parameter.value)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
        try:
            apply(candidate)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        current.update(candidate)
        return SetParametersResult(successful=True)

    return callback


def configure_time_callback(settings: Sequence[Setting], configured: Callable[[], bool]
                            ) -> Callable[[list[Parameter]], SetParametersResult]:
    """
    Build the on-set-parameters callback of a lifecycle node's settings that are not live.

    Such a value is checked and taken while the node is unconfigured (the
    next configure reads it); once ``configured()``, it is refused with the
    way to change it.
    """
    by_name = {item.name: item for item in settings if not item.live}

    def callback(parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            item = by_name.get(parameter.name)
            if item is None:
                continue
            if configured():
                return SetParametersResult(successful=False, reason=(
                    f"parameter '{item.name}' is read at configure: deactivate and cleanup "
                    'the node, set it, then configure again'))
            try:
                read(item, parameter.value)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    return callback


def shadowed_overrides(argv: Sequence[str], node_names: Iterable[str]) -> list[str]:
    """
    Return one line for each ``-p name:=value`` that a parameter file's node entry overrides.

    ROS's rule: a ``-p`` value is stored under ``/**``, and a node's own entry
    in a ``--params-file`` (its name, ``/name`` or its namespaced name) wins
    over it whatever the order on the command line -- so ``-p
    compensate_mismatch:=true`` is silently ignored when the file says
    ``tracking_controller: ros__parameters: compensate_mismatch: false``.
    ``node_names`` are each node's name and fully qualified name.
    """
    import yaml  # only when called: parameter files are YAML
    ros_args = _ros_arguments(argv)
    given = [value.split(':=', 1)[0] for flag, value in zip(ros_args, ros_args[1:])
             if flag in ('-p', '--param') and ':=' in value]
    files = [value for flag, value in zip(ros_args, ros_args[1:]) if flag == '--params-file']
    names = {n.strip('/') for n in node_names}
    lines = []
    for path in files:
        try:
            document = yaml.safe_load(open(path)) or {}
        except (OSError, yaml.YAMLError):
            continue  # rcl has already refused a file it could not read
        for section, entry in document.items() if isinstance(document, dict) else ():
            params = entry.get('ros__parameters', {}) if isinstance(entry, dict) else {}
            if str(section).strip('/') not in names or not isinstance(params, dict):
                continue
            for name in given:
                if name in params:
                    lines.append(f"-p {name} is overridden by {path}'s {section} entry ({name}: "
                                 f"{params[name]!r}): a node's own entry wins over -p; change "
                                 'it in the file, or use a copy without that line')
    return lines


def _ros_arguments(argv: Sequence[str]) -> list[str]:
    """Return the arguments after the first ``--ros-args`` (up to a closing ``--``)."""
    if '--ros-args' not in argv:
        return []
    rest = list(argv[list(argv).index('--ros-args') + 1:])
    return rest[:rest.index('--')] if '--' in rest else rest
