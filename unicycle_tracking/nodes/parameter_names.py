# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Every parameter name that one of the package's executables declares.

The runner warns about a parameter given to a process that none of its
nodes declares, unless another of the package's nodes does (a shared
parameter file's ``/**`` section, a ``-p`` meant for the others): see
:func:`unicycle_tracking.ros.parameters.unknown_parameters`.
"""

from __future__ import annotations

import functools


@functools.cache
def package_parameter_names() -> frozenset[str]:
    """Return the names every executable's settings declare."""
    # Imported when called (from a main()), not at import: each of these
    # modules imports this one.
    from unicycle_tracking.nodes import (
        fleet, fleet_simulator, path_follower, physics_base, recorder, reference_publisher,
        stack, tracking_controller, unicycle_simulator)
    modules = (fleet, fleet_simulator, path_follower, physics_base, recorder,
               reference_publisher, stack, tracking_controller, unicycle_simulator)
    return frozenset(item.name for module in modules for item in module.SETTINGS)
