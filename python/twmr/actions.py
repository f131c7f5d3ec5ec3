"""What a law asks for at a control update, at the three levels a researcher works at (as
``twmr_sim::Action`` in Rust)."""

from __future__ import annotations

from typing import NamedTuple, Tuple, Union


class Builtin(NamedTuple):
    """The built-in controller, untouched: backstepping, velocity loop, torque limiter."""

    kind: int = 0


class Velocity(NamedTuple):
    """A body-velocity command in place of the backstepping output, through the built-in
    command limits, velocity loop and torque limiter. ``v`` m/s along the heading, ``omega``
    rad/s about z."""

    v: float
    omega: float


class Torque(NamedTuple):
    """Wheel torques (N*m, positive drives forward), after the motors' torque-speed limits
    only: no command limits, no limiter."""

    right: float
    left: float


class LimitedTorque(NamedTuple):
    """Wheel torques (N*m) through the scene's torque limiter first, then the motor limits."""

    right: float
    left: float


Action = Union[Builtin, Velocity, Torque, LimitedTorque, None]

#: The kind codes of the native module, by action type.
KINDS = {Builtin: 0, Velocity: 1, Torque: 2, LimitedTorque: 3}

#: Kind codes by name, for the batch's ``step(values, kind=...)``.
KIND_NAMES = {"builtin": 0, "velocity": 1, "torque": 2, "limited_torque": 3}


def encode(action: Action) -> Tuple[int, float, float]:
    """``(kind, a, b)`` of an action; ``None`` is the built-in controller."""
    if action is None or isinstance(action, Builtin):
        return (0, 0.0, 0.0)
    kind = KINDS.get(type(action))
    if kind is None:
        raise TypeError(
            f"action {action!r}: expected twmr.Builtin(), twmr.Velocity(v, omega), "
            "twmr.Torque(right, left) or twmr.LimitedTorque(right, left)"
        )
    a, b = action
    return (kind, float(a), float(b))
