# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Keep DDS on this machine and give this test process a domain of its own.

Every test process claims a free ROS_DOMAIN_ID (1..100) with an exclusive
file lock, so parallel runs (a developer's and CI's, two pytest sessions)
never see each other; discovery is limited to localhost. Child processes
(the nodes under test) inherit both variables.
"""

import fcntl
import os
from pathlib import Path
import tempfile

LOCK_DIR = Path(tempfile.gettempdir()) / 'unicycle_tracking_domains'
_lock_handle = None


def _claim_domain_id() -> int:
    global _lock_handle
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
        _lock_handle = handle  # held until this process exits
        return domain
    raise RuntimeError(f'no free ROS_DOMAIN_ID under {LOCK_DIR}')


def pytest_configure(config):
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")
