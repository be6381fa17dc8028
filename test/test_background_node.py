# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""BackgroundNode.call: a function run in the spin thread, its value or error handed back."""

import threading

import pytest
from unicycle_tracking.ros.background import BackgroundNode


def test_a_call_runs_in_the_spin_thread_and_its_error_leaves_the_spin_going():
    with BackgroundNode('background_call') as background:
        assert background.call(threading.current_thread) is not threading.current_thread()
        with pytest.raises(ValueError):
            background.call(lambda: int('not a number'))
        assert background.call(lambda: 'still spun') == 'still spun'


def test_a_call_times_out_while_the_spin_is_held_and_is_refused_once_closed():
    background = BackgroundNode('background_held')
    held, release = threading.Event(), threading.Event()
    holder = threading.Thread(target=background.call, args=(
        lambda: held.set() or release.wait(),))
    holder.start()
    held.wait()
    try:
        with pytest.raises(TimeoutError):
            background.call(lambda: None, timeout=0.2)
    finally:
        release.set()
        holder.join()
    background.close()
    with pytest.raises(RuntimeError, match='closed'):
        background.call(lambda: None)
