# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Tracking controllers, registered by name in :data:`CONTROLLERS`.

``spatial`` is the paper's law; ``kanayama``, ``panteley`` and ``ramsete`` are
the body-fixed laws it is compared with. Rodriguez-Cortes (2022), the paper's
other comparison, is not implemented: its law is not in the material we have.
"""

from unicycle_tracking.core.control.controllers import (  # noqa: F401
    kanayama, panteley, ramsete, spatial)
from unicycle_tracking.core.control.controllers.base import (  # noqa: F401
    Controller, CONTROLLERS, make_controller)
