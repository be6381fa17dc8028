# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Installed executables as processes, found the way ``ros2 run`` finds them.

:func:`executable` takes the package prefix from the ament index
(AMENT_PREFIX_PATH) and returns ``<prefix>/lib/unicycle_tracking/NAME``.
:class:`NodeProcess` runs one with its output in a log file, and stops it
with a signal (killing it only if it ignores the signal).
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import tempfile
from typing import Any

from ament_index_python.packages import get_package_prefix, get_package_share_directory

PACKAGE = 'unicycle_tracking'


def executable(name: str) -> str:
    """Return the path ``ros2 run unicycle_tracking <name>`` would execute."""
    path = Path(get_package_prefix(PACKAGE)) / 'lib' / PACKAGE / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise FileNotFoundError(f'no executable {name!r} in {path.parent}')
    return str(path)


def share_file(*parts: str) -> Path:
    """Return a file installed under share/unicycle_tracking."""
    return Path(get_package_share_directory(PACKAGE), *parts)


class NodeProcess:
    """One installed executable running as its own process, output to a log file."""

    def __init__(self, name: str, *ros_args: str, log_dir: Path | None = None) -> None:
        self.name = name
        if log_dir is None:
            handle = tempfile.NamedTemporaryFile(prefix=f'{name}-', suffix='.log', delete=False)
        else:
            log_dir.mkdir(parents=True, exist_ok=True)
            handle = open(log_dir / f'{name}.log', 'wb')
        self.log_path = Path(handle.name)
        self.process = subprocess.Popen([executable(name), '--ros-args', *ros_args],
                                        stdout=handle, stderr=subprocess.STDOUT)
        handle.close()

    def running(self) -> bool:
        """Return True while the process has not exited."""
        return self.process.poll() is None

    def wait(self, timeout: float) -> int:
        """Wait for the process to exit by itself; return its exit code."""
        return self.process.wait(timeout=timeout)

    def stop(self, signum: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Send ``signum`` and wait for the exit code; kill and raise if it does not exit."""
        if self.process.poll() is None:
            self.process.send_signal(signum)
            try:
                return self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
                raise RuntimeError(f'{self.name} ignored signal {signum}:\n{self.log()}')
        return self.process.returncode

    def log(self) -> str:
        """Return everything the process printed."""
        return self.log_path.read_text(errors='replace')

    def __enter__(self) -> 'NodeProcess':
        return self

    def kill(self) -> None:
        """Kill the process if it still runs (the cleanup after a failure)."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def __exit__(self, *exc: Any) -> None:
        self.kill()
