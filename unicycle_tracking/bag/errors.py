# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""The bag layer's exceptions: one root, :class:`BagError`, each message one line."""

from unicycle_tracking import Error


class BagError(Error):
    """A bag that cannot be read or written; the message is one line."""


class BagExists(BagError, FileExistsError):
    """The output bag directory exists already (the writer never replaces a bag)."""


class BagWriteError(BagError):
    """Writing failed (a full disk, a read-only or vanished target); says what to do next."""
