# Copyright 2026 The unicycle_tracking authors
# Licensed under the Apache License, Version 2.0 (see LICENSE)
"""
The controller interface, its registry, gain validation and saturation.

A controller maps (state X, reference X_d, reference input u_d) to a command
u = (Omega, v). The same call serves a scalar state (``m=math``, floats) and
a batch of states (``m=numpy``, arrays), so each law is written once. A law
needs no time step: the only dt-dependent piece, the ``discrete``
feed-forward, is computed from the reference by
:mod:`unicycle_tracking.core.control.feedforward` and passed in as u_d.

Gains are dataclass fields declared with :func:`gain`: settings of
:mod:`core.settings` (a description and the check of the allowed range,
``above < gain <= at_most``, live), the same kind of field as a node's
configuration, which the ROS node declares as ``<controller>.<gain>``
parameters; the node and the core apply the same check and cannot disagree
on what is allowed.

Adding a law is one file in this folder and its test, nothing else to edit:
the package imports every module here. The file holds a frozen dataclass
subclass of :class:`Controller` decorated with :func:`register`, whose class
attribute ``name`` is its registry key and the prefix of its parameters,
whose fields are its gains (each declared with :func:`gain`), and which
implements :meth:`Controller.command`, the one abstract method, with the math
of ``m`` (``m.sin``, ``m.cos``; no ``if`` on a value, which a batch has many
of) so that floats and arrays take the same code. The rest of the interface has defaults for a law
without an error frame (``has_error_frame``, ``frame_origin``,
``with_frame_origin``, ``linearisation_gains``: see the spatial law). The tests
parametrised over :data:`CONTROLLERS` then run it; ``docs/parameters.md`` is
written again from the settings (``python -m
unicycle_tracking.nodes.parameter_reference --output docs/parameters.md``)
and ``docs/controllers.md`` gets its row.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
import dataclasses
import math
from typing import Any, ClassVar, TypeVar

from unicycle_tracking.core.config import validation
from unicycle_tracking.core.config.settings import checked_value, setting, settings_of
from unicycle_tracking.core.geometry.se2 import Pose, UnicycleInput

MAX_GAIN = 100.0  # beyond it a law commands hundreds of m/s for centimetres of error


def gain(default: float, description: str, *, above: float = 0.0,
         at_most: float = MAX_GAIN, below: float | None = None) -> Any:
    """Declare a gain: a live setting in (``above``, ``at_most``], or (``above``, ``below``)."""
    check = (validation.bounded(above, at_most, low_open=True) if below is None
             else validation.bounded(above, below, low_open=True, high_open=True))
    return setting(default, description, check, live=True)


@dataclasses.dataclass(frozen=True)
class Controller(ABC):
    """A tracking law; subclasses are frozen dataclasses of their gains."""

    name: ClassVar[str]

    def __post_init__(self) -> None:
        prefix = f'{self.name}.'  # as the node declares them
        for item in settings_of(type(self), prefix):
            checked_value(item, getattr(self, item.name[len(prefix):]))

    @abstractmethod
    def command(self, state: Pose, reference: Pose, reference_input: UnicycleInput,
                m: Any = math) -> UnicycleInput:
        """Return u = (Omega, v) for the state, the reference and its input."""

    # --- the error frame: a law whose error depends on where it is taken ------
    #: True for a law computed in an error frame with an origin (the spatial law,
    #: whose E = X X_d^-1 is not invariant to translations of the frame): the loop's
    #: error-origin rule places and moves that origin (core.control.error_origin).
    has_error_frame: ClassVar[bool] = False

    @property
    def frame_origin(self) -> tuple[float, float]:
        """Return the origin [x, y] of the frame the law's error is taken in ((0, 0): none)."""
        return (0.0, 0.0)

    def with_frame_origin(self, origin: tuple[float, float]) -> 'Controller':
        """Return the law with its error frame at ``origin`` (the same law without one)."""
        return self

    def linearisation_gains(self) -> tuple[float, float]:
        """Return (k_Omega, k_v) of F = Ad B K B^T Ad^T S near E = I (linearisation)."""
        raise NotImplementedError(f'{self.name} has no error frame to linearise')


CONTROLLERS: dict[str, type[Controller]] = {}
ControllerType = TypeVar('ControllerType', bound=type[Controller])


def register(cls: ControllerType) -> ControllerType:
    """Class decorator: make a controller constructible by its ``name`` (taken once)."""
    taken = CONTROLLERS.get(cls.name)
    if taken is not None and (taken.__module__, taken.__qualname__) != (
            cls.__module__, cls.__qualname__):  # the same class imported again is no clash
        raise ValueError(f'controller name {cls.name!r} of {cls.__module__}.{cls.__qualname__}'
                         f' is taken by {taken.__module__}.{taken.__qualname__}')
    CONTROLLERS[cls.name] = cls
    return cls


def make_controller(name: str, **gains: Any) -> Controller:
    """Build a registered controller; ValueError naming the problem otherwise."""
    try:
        cls = CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f'controller: got {name!r}, allowed: {", ".join(sorted(CONTROLLERS))}') from None
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(gains) - known
    if unknown:
        raise ValueError(f'{name}: unknown gains {sorted(unknown)}; allowed: {sorted(known)}')
    return cls(**gains)
