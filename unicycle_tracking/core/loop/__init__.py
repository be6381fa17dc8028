# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
One tracking step, and the safety around it.

reference_buffer: the reference at an odometry stamp; tracking: one step;
gate: when to command and what; loop_config: the loop's settings and what
they build; origin_search: the auto error origin's search; health:
/diagnostics; goal_checks: Nav2's goal and progress checkers;
transform_watch: how old a transform may be; answer_tally: a fleet's answers
by cycle; collision: the footprint along the path on the local costmap, and
the reference stopped short of an obstacle.
"""
