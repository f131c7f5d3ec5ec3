"""The robot as robots/twmr.urdf describes it, and the closed forms of the three cases.

Everything an engine needs (masses, inertias, joint and collision origins, wheel radius, half
track, caster) is read from the repository's URDF here, so the URDF stays the one source of
truth; the engines build their models from a `Robot`, never from numbers of their own.

Frames: base_link's origin is Q, the axle midpoint, x forward, y left, z up; Q stands R above
the ground. Wheel arrays are [right, left].
"""
from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
URDF = os.path.join(REPO, "robots", "twmr.urdf")
GRAVITY = 9.81


def _vec(text, default="0 0 0"):
    return tuple(float(v) for v in (text or default).split())


@dataclass
class Body:
    """One URDF link: mass, COM and principal inertia in the link frame (diagonal in this URDF)."""
    mass: float
    com: tuple
    inertia: tuple          # (ixx, iyy, izz)


@dataclass
class Robot:
    chassis: Body
    chassis_box: tuple      # full extents (x, y, z)
    chassis_box_origin: tuple
    wheel: Body
    wheel_radius: float
    wheel_width: float
    half_track: float       # wheels at y = -a (right) and y = +a (left)
    caster: Body
    caster_radius: float
    caster_origin: tuple    # caster centre in base_link's frame
    motor_peak_torque: float    # the wheel joints' <limit effort>
    motor_no_load_speed: float  # the wheel joints' <limit velocity>
    urdf_path: str

    # -- derived --------------------------------------------------------------------------
    @property
    def mass(self):
        return self.chassis.mass + 2 * self.wheel.mass + self.caster.mass

    @property
    def wheel_spin_inertia(self):
        return self.wheel.inertia[1]     # about the joint axis, y

    @property
    def effective_mass(self):
        """m + 2 I_w / R^2: the mass equal wheel torques accelerate when the wheels roll."""
        return self.mass + 2 * self.wheel_spin_inertia / self.wheel_radius ** 2

    @property
    def com(self):
        """(x, z) of the whole robot's COM; x relative to Q, z above the ground."""
        r = self.wheel_radius
        parts = [(self.chassis.mass, self.chassis.com[0], r + self.chassis.com[2]),
                 (2 * self.wheel.mass, 0.0, r),
                 (self.caster.mass, self.caster_origin[0], r + self.caster_origin[2])]
        m = sum(p[0] for p in parts)
        return (sum(p[0] * p[1] for p in parts) / m, sum(p[0] * p[2] for p in parts) / m)

    @property
    def yaw_inertia_about_q(self):
        """Yaw inertia of the whole robot about the vertical through Q."""
        total = self.chassis.inertia[2] + self.chassis.mass * (self.chassis.com[0] ** 2 + self.chassis.com[1] ** 2)
        total += 2 * (self.wheel.inertia[2] + self.wheel.mass * self.half_track ** 2)
        total += self.caster.inertia[2] + self.caster.mass * (self.caster_origin[0] ** 2 + self.caster_origin[1] ** 2)
        return total

    @property
    def caster_lever(self):
        """L: how far behind the wheel contacts the caster touches the ground."""
        return -self.caster_origin[0]

    def static_loads(self, g_normal=GRAVITY):
        """(N per wheel, N caster) at rest on level ground (three contacts, statics)."""
        xg, _ = self.com
        n_c = self.mass * g_normal * (-xg) / self.caster_lever
        return (self.mass * g_normal - n_c) / 2, n_c

    def loads_under_acceleration(self, a):
        """(N per wheel, N caster) under a forward acceleration a with the wheels rolling:
        d'Alembert about the wheel contacts, with the wheels' spin angular momentum 2 I_w u / R
        (docs/model.md, LoadModel): the caster gains (m h + 2 I_w / R) a / L."""
        n_w0, n_c0 = self.static_loads()
        _, h = self.com
        dn = (self.mass * h + 2 * self.wheel_spin_inertia / self.wheel_radius) * a / self.caster_lever
        return n_w0 - dn / 2, n_c0 + dn


def load(path=URDF, right="wheel_right_joint", left="wheel_left_joint", caster="caster_link"):
    root = ET.parse(path).getroot()
    links = {l.get("name"): l for l in root.findall("link")}
    joints = {j.get("name"): j for j in root.findall("joint")}

    def body(link):
        i = link.find("inertial")
        it = i.find("inertia")
        return Body(float(i.find("mass").get("value")),
                    _vec(i.find("origin").get("xyz") if i.find("origin") is not None else None),
                    (float(it.get("ixx")), float(it.get("iyy")), float(it.get("izz"))))

    def origin(elem):
        o = elem.find("origin")
        return _vec(o.get("xyz") if o is not None else None)

    jr, jl = joints[right], joints[left]
    for j in (jr, jl):
        if _vec(j.find("axis").get("xyz")) != (0.0, 1.0, 0.0):
            raise ValueError(f"{j.get('name')}: the scripts assume the wheel axis along y")
    wheel_link = links[jr.find("child").get("link")]
    cyl = wheel_link.find("collision/geometry/cylinder")
    base = links[jr.find("parent").get("link")]
    box = base.find("collision/geometry/box")
    caster_link = links[caster]
    caster_joint = next(j for j in joints.values() if j.find("child").get("link") == caster)
    sphere = caster_link.find("collision/geometry/sphere")
    y_r, y_l = origin(jr)[1], origin(jl)[1]
    if abs(y_r + y_l) > 1e-9:
        raise ValueError("the scripts assume the wheels symmetric about Q")
    return Robot(chassis=body(base), chassis_box=_vec(box.get("size")),
                 chassis_box_origin=origin(base.find("collision")),
                 wheel=body(wheel_link), wheel_radius=float(cyl.get("radius")),
                 wheel_width=float(cyl.get("length")), half_track=y_l,
                 caster=body(caster_link), caster_radius=float(sphere.get("radius")),
                 caster_origin=origin(caster_joint),
                 motor_peak_torque=float(jr.find("limit").get("effort")),
                 motor_no_load_speed=float(jr.find("limit").get("velocity")), urdf_path=path)


# ---------------------------------------------------------------- closed forms
def traction_threshold(rb: Robot, mu):
    """Equal torque tau on both wheels, level ground, rolling from rest.

    Rolling: (m + 2 I_w/R^2) a = 2 tau / R. Each wheel: I_w a/R = tau - R F, so F = m a / 2.
    Load per wheel: N(a) = N0 - (m h + 2 I_w/R) a / (2 L). Stick iff F <= mu N(a):
        a* = mu m g s0 / (m + mu (m h + 2 I_w/R) / L),  s0 = 1 - |x_G| / L,
        tau* = R (m + 2 I_w/R^2) a* / 2.
    Returns (tau*, a*, N per wheel at a*)."""
    m, r = rb.mass, rb.wheel_radius
    _, h = rb.com
    n_w0, _ = rb.static_loads()
    k = (m * h + 2 * rb.wheel_spin_inertia / r) / rb.caster_lever
    a = mu * 2 * n_w0 / (m + mu * k)
    tau = r * rb.effective_mass * a / 2
    return tau, a, rb.loads_under_acceleration(a)[0]


def torque_from_load(rb: Robot, mu, n_wheel):
    """The threshold torque if the wheel carries n_wheel (the engine's own load):
    tau = R (m_eff / m) mu N."""
    return rb.wheel_radius * rb.effective_mass / rb.mass * mu * n_wheel


def incline_acceleration(mu, alpha_deg, g=GRAVITY):
    """Block on an incline, every contact at mu, the wheels braked: held iff mu >= tan(alpha),
    else sliding down at g (sin a - mu cos a). Returns the downhill acceleration (0 if held)."""
    a = math.radians(alpha_deg)
    return max(0.0, g * (math.sin(a) - mu * math.cos(a)))


if __name__ == "__main__":
    rb = load()
    print(rb)
    print("mass", rb.mass, "m_eff", rb.effective_mass, "com", rb.com, "L", rb.caster_lever,
          "static", rb.static_loads())
    for mu in (0.2, 0.7):
        print("mu", mu, "tau*, a*, N*", traction_threshold(rb, mu))
    for mu in (0.1, 0.15, 0.3):
        print("incline 10 deg mu", mu, incline_acceleration(mu, 10.0))
