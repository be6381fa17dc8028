# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
Typed settings and their checks.

settings: one declaration per parameter (name, default, description, check,
live); validation: the checks, the same at start-up and live.
"""
