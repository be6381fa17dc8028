# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""Benchmarks: each figure a ratio against a baseline measured in the same run."""
