# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Claim a free ROS_DOMAIN_ID on this machine, so parallel runs never meet.

A domain (1..100) is taken with an exclusive, non-blocking lock on a file in
the temporary directory, held until the claiming process exits. Tests and
the experiment runner use it; discovery is limited to localhost alongside.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import tempfile
from typing import IO

LOCK_DIR = Path(tempfile.gettempdir()) / 'unicycle_tracking_domains'
_held: list[IO[str]] = []


def claim_domain_id() -> int:
    """Lock and return a domain id no other claiming process holds."""
    LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % 100
    for i in range(100):
        domain = 1 + (start + i) % 100
        handle = open(LOCK_DIR / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held.append(handle)
        return domain
    raise RuntimeError(f'no free ROS_DOMAIN_ID under {LOCK_DIR}')


def isolate(domain: int | None = None) -> int:
    """Keep discovery on localhost in ``domain`` (None: claim a private one); return its id."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_DOMAIN_ID'] = str(claim_domain_id() if domain is None else domain)
    return int(os.environ['ROS_DOMAIN_ID'])
