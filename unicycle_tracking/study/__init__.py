# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The offline study of the paper: never imported by what runs on a robot.

paper: the Section 6 runs; paper_readings; robustness: imperfect bases;
metrics; plotting; report.
"""
