# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Simulated bases and clocks.

unicycle_model: the kinematic base and its impairments; simulation: offline
closed loops; sim_clock: the simulator's clock strategies; physics: bases in
Bullet physics (pybullet, imported only there) for the test bench.
"""
