"""twmr's controller, re-implemented for the peers: the same closed loop on every engine.

A circle reference, Kanayama's backstepping law (eq. 27), the command saturated and
rate-limited (v_max, a_max, omega_max, alpha_max), the `paper` velocity law with the COM-offset
terms (F1 = m v_d' + k_a E_v - m d w^2, tau2 = I w_d' + k_b E_w + m d v w, with
m = m_robot + 2 I_w/R^2 and I = I_Q + 2 I_w a^2/R^2), the torque split
tau_R,L = (R/2)(F1 +- tau2/a), and the motors' torque-speed line. No torque limiter (the
combined-slip scene has none). docs/model.md states these equations; `check_against_csv`
feeds twmr's own recorded states through this port and compares the torques it applied.
"""
from __future__ import annotations

import math


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class CircleReference:
    def __init__(self, center, radius, omega, phase=0.0):
        self.c, self.r, self.w, self.phase = center, radius, omega, phase

    def __call__(self, t):
        a = self.w * t + self.phase
        x = self.c[0] + self.r * math.cos(a)
        y = self.c[1] + self.r * math.sin(a)
        v = abs(self.r * self.w)
        theta = a + math.copysign(math.pi / 2, self.w)
        return x, y, theta, v, self.w


class Controller:
    def __init__(self, rb, scene):
        """rb: robot.Robot; scene: twmr's resolved scene (summary['scene'])."""
        c = scene["controller"]
        if c["velocity_law"] != "paper" or scene["limiter"]["mode"] != "off":
            raise ValueError("the port covers the paper law without a limiter only")
        self.k1, self.k2, self.k3 = c["k1"], c["k2"], c["k3"]
        self.k_a, self.k_b = c["k_a"], c["k_b"]
        self.v_max, self.a_max = c["v_max"], c["a_max"]
        self.w_max, self.alpha_max = c["omega_max"], c["alpha_max"]
        r, a, iw = rb.wheel_radius, rb.half_track, rb.wheel_spin_inertia
        self.m = rb.effective_mass
        self.inertia = rb.yaw_inertia_about_q + 2 * iw * a * a / (r * r)
        self.md = rb.mass * rb.com[0] if c["com_compensation"] else 0.0
        self.r, self.a = r, a
        self.peak = rb.motor_peak_torque if scene["robot"]["motor_peak_torque"] is None \
            else scene["robot"]["motor_peak_torque"]
        self.speed = rb.motor_no_load_speed if scene["robot"]["motor_no_load_speed"] is None \
            else scene["robot"]["motor_no_load_speed"]
        tr = scene["trajectory"]
        if tr["type"] != "circle":
            raise ValueError("the port covers a circle reference only")
        self.ref = CircleReference(tr["center"], tr["radius"], tr["omega"], tr.get("phase", 0.0))
        self.prev = None

    def motor(self, tau, spin):
        tau = max(-self.peak, min(self.peak, tau))
        if tau * spin > 0.0:
            avail = self.peak * max(0.0, 1.0 - abs(spin) / self.speed)
            tau = max(-avail, min(avail, tau))
        return tau

    def update(self, t, x, y, theta, v, omega, spin_r, spin_l, dt):
        """Measured pose and velocities of Q and the wheel spins -> applied (tau_R, tau_L)."""
        xr, yr, thr, vr, wr = self.ref(t)
        s, c = math.sin(theta), math.cos(theta)
        dx, dy = xr - x, yr - y
        xe, ye = c * dx + s * dy, -s * dx + c * dy
        the = wrap(thr - theta)
        raw_v = vr * math.cos(the) + self.k1 * xe
        raw_w = wr + vr * (self.k2 * ye + self.k3 * math.sin(the))
        tv = max(-self.v_max, min(self.v_max, raw_v))
        tw = max(-self.w_max, min(self.w_max, raw_w))
        pv, pw = self.prev if self.prev is not None else (v, omega)
        vd = pv + max(-self.a_max * dt, min(self.a_max * dt, tv - pv))
        wd = pw + max(-self.alpha_max * dt, min(self.alpha_max * dt, tw - pw))
        self.prev = (vd, wd)
        vd_dot, wd_dot = (vd - pv) / dt, (wd - pw) / dt
        force = self.m * vd_dot + self.k_a * (vd - v) - self.md * omega * omega
        moment = self.inertia * wd_dot + self.k_b * (wd - omega) + self.md * v * omega
        tau_r = self.r / 2 * (force + moment / self.a)
        tau_l = self.r / 2 * (force - moment / self.a)
        return self.motor(tau_r, spin_r), self.motor(tau_l, spin_l), math.hypot(dx, dy)


def check_against_csv(rb, scene, cols, dt):
    """Largest |tau_port - tau_twmr| over a twmr run, the port fed twmr's recorded states."""
    ctl = Controller(rb, scene)
    worst = 0.0
    for k, t in enumerate(cols["t"]):
        tr, tl, _ = ctl.update(t, cols["x"][k], cols["y"][k], cols["theta"][k], cols["v"][k],
                               cols["omega"][k], cols["spin_rate_right"][k], cols["spin_rate_left"][k], dt)
        worst = max(worst, abs(tr - cols["torque_applied_right"][k]), abs(tl - cols["torque_applied_left"][k]))
    return worst
