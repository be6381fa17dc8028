# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Spatial-error trajectory tracking for the kinematic unicycle on SE(2).

:class:`Error` is the root of every exception the package raises on
purpose (a bad parameter, a start-up that cannot happen, a bad message, a
bad bag, a failed run); each also keeps the standard base callers catch
(``ValueError``, ``FileExistsError``, ``RuntimeError``) as its second base.
"""


class Error(Exception):
    """The package's exception root; its message is one line."""
