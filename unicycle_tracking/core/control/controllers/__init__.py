# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Tracking controllers, registered by name in :data:`CONTROLLERS`.

``spatial`` is the paper's law; ``kanayama``, ``panteley`` and ``ramsete`` are
the body-fixed laws it is compared with. Rodriguez-Cortes (2022), the paper's
other comparison, is not implemented: its law is not in the material we have.

A law is registered by being here: importing this package imports every
module of its folder (:func:`discover_laws`, in the order of their names, so
the order of :data:`CONTROLLERS` is the same at every start), and each law's
``@register`` enters it. How to write one: :mod:`.base`.
"""

import importlib
import pkgutil

from unicycle_tracking.core.control.controllers.base import (  # noqa: F401
    Controller, CONTROLLERS, make_controller, register)


def discover_laws() -> tuple[str, ...]:
    """Import every module of the package's folders, sorted by name; return their names."""
    names = sorted({info.name for info in pkgutil.iter_modules(__path__)})
    for name in names:
        importlib.import_module(f'{__name__}.{name}')
    return tuple(names)


discover_laws()
