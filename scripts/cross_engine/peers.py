"""The robot in MuJoCo and in PyBullet, behind one small interface.

Each `*Sim` builds the robot of a `robot.Robot` (read from robots/twmr.urdf) on a flat ground
plane at z = 0 and exposes:

    settle(seconds)          zero torque, to let the contacts take the load
    set_motion(v, omega)     Q's forward speed and yaw rate, the wheels rolling without slip
    step(tau_right, tau_left)
    read() -> State          pose and velocities of Q, and per wheel spin, slip and contact force

A slope is made as twmr makes it: the plane stays level and gravity is turned (exact for a
uniform incline), g = g (-sin a, 0, -cos a) for an incline rising along +x.

Wheels are spheres of radius R by default (one contact point each, the shape twmr uses by
default and the closed forms assume); `wheel_shape="cylinder"` uses the URDF's cylinder.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field

from robot import GRAVITY, Robot

SLIP_THRESHOLD = 0.01   # m/s, as twmr's physics.slip_threshold


@dataclass
class Wheel:
    spin: float = 0.0          # rad/s about the axle (+ = rolling forward)
    slip_long: float = 0.0     # s_x = -v_c . heading  (= R spin - u_i for a rigid wheel)
    slip_lat: float = 0.0      # s_y = v_c . axle
    normal: float = 0.0        # N, contact normal force on the wheel
    f_long: float = 0.0        # N, friction on the wheel along the heading
    f_lat: float = 0.0         # N, friction on the wheel along the axle (left)
    in_contact: bool = False

    @property
    def slip(self):
        return math.hypot(self.slip_long, self.slip_lat)


@dataclass
class State:
    x: float
    y: float
    theta: float
    u: float                   # Q's velocity along the heading
    w: float                   # Q's velocity along the axle (left)
    r: float                   # yaw rate
    vx: float                  # Q's world velocity
    vy: float
    wheels: list = field(default_factory=list)   # [right, left]
    caster_normal: float = 0.0


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _quat_wxyz_to_mat(w, x, y, z):
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def _planar_frame(rot):
    """Heading and axle directions in the ground plane from the chassis rotation matrix."""
    hx, hy = rot[0][0], rot[1][0]
    n = math.hypot(hx, hy)
    h = (hx / n, hy / n, 0.0)
    return h, (-h[1], h[0], 0.0)


def _wheel_slip(hub_v, wheel_omega, offset, heading, axle):
    """Slip of the wheel's material point at `offset` from the hub: the contact point the
    engine reports (the midpoint of the penetration, as twmr measures it: a soft contact sinks
    the wheel, and a point R below the hub would read delta * spin of false slip)."""
    rel = _cross(wheel_omega, offset)
    vc = (hub_v[0] + rel[0], hub_v[1] + rel[1], hub_v[2] + rel[2])
    return -_dot(vc, heading), _dot(vc, axle)


def _offset(points, hub, radius):
    """From the hub to the mean of the wheel's contact points (R straight down if none)."""
    if not points:
        return (0.0, 0.0, -radius)
    n = len(points)
    return tuple(sum(p[k] for p in points) / n - hub[k] for k in range(3))


def gravity_vector(slope_deg=0.0):
    a = math.radians(slope_deg)
    return (-GRAVITY * math.sin(a), 0.0, -GRAVITY * math.cos(a))


class Setup:
    """What a case asks of an engine (one place, so both engines get the same)."""

    def __init__(self, mu, caster_mu=0.0, slope_deg=0.0, wheels_locked=False,
                 pose=(0.0, 0.0, 0.0), dt=0.001, wheel_shape="sphere"):
        self.mu = mu
        self.caster_mu = caster_mu
        self.slope_deg = slope_deg
        self.wheels_locked = wheels_locked
        self.pose = pose            # (x, y, theta) of Q
        self.dt = dt
        self.wheel_shape = wheel_shape


# ============================================================================ MuJoCo
class MujocoSim:
    engine = "mujoco"

    def __init__(self, rb: Robot, s: Setup, cone="elliptic", noslip_iterations=0,
                 iterations=100):
        import mujoco
        self.mj = mujoco
        self.rb, self.s = rb, s
        self.cone, self.noslip, self.iterations = cone, noslip_iterations, iterations
        self.model = mujoco.MjModel.from_xml_string(self.xml())
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        m = self.model
        self.geom_wheel = [m.geom("wheel_right").id, m.geom("wheel_left").id]
        self.geom_caster = m.geom("caster").id
        self.body_wheel = [m.body("wheel_right").id, m.body("wheel_left").id]
        if s.wheels_locked:
            self.dof_wheel = None
        else:
            self.dof_wheel = [m.joint("right").dofadr[0], m.joint("left").dofadr[0]]
        self._f6 = __import__("numpy").zeros(6)
        self.t = 0.0

    def describe(self):
        o = self.model.opt
        return (f"MuJoCo {self.mj.__version__}: dt {o.timestep * 1e3:g} ms, {self.cone} cone, "
                f"Newton solver, {o.iterations} iterations, noslip_iterations {o.noslip_iterations}, "
                f"Euler integrator, default solref (0.02, 1) / solimp (0.9, 0.95, 0.001), "
                f"wheels {self.s.wheel_shape}")

    def xml(self):
        rb, s = self.rb, self.s
        g = gravity_vector(s.slope_deg)
        x, y, th = s.pose
        q = (math.cos(th / 2), 0, 0, math.sin(th / 2))
        c, w, k = rb.chassis, rb.wheel, rb.caster
        half = " ".join(f"{v / 2}" for v in rb.chassis_box)
        bo = " ".join(map(str, rb.chassis_box_origin))

        def inertial(b):
            return (f'<inertial pos="{b.com[0]} {b.com[1]} {b.com[2]}" mass="{b.mass}" '
                    f'diaginertia="{b.inertia[0]} {b.inertia[1]} {b.inertia[2]}"/>')

        if s.wheel_shape == "sphere":
            wgeom = f'type="sphere" size="{rb.wheel_radius}"'
        else:
            wgeom = f'type="cylinder" size="{rb.wheel_radius} {rb.wheel_width / 2}" zaxis="0 1 0"'

        def wheel(name, yy):
            joint = "" if s.wheels_locked else f'<joint name="{name}" type="hinge" axis="0 1 0"/>'
            return f"""
      <body name="wheel_{name}" pos="0 {yy} 0">
        {joint}
        {inertial(w)}
        <geom name="wheel_{name}" {wgeom} friction="{s.mu} 0 0" condim="3" priority="1"/>
      </body>"""

        # priority="1" on the robot's geoms: their friction (and condim) is the contact's, not
        # the max with the ground's. A frictionless caster is condim 1 (normal force only).
        caster_condim = 3 if s.caster_mu > 0 else 1
        actuators = "" if s.wheels_locked else """
  <actuator>
    <motor name="tau_right" joint="right" gear="1"/>
    <motor name="tau_left" joint="left" gear="1"/>
  </actuator>"""
        return f"""
<mujoco model="twmr">
  <option timestep="{s.dt}" gravity="{g[0]} {g[1]} {g[2]}" cone="{self.cone}" integrator="Euler"
          solver="Newton" iterations="{self.iterations}" noslip_iterations="{self.noslip}"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" friction="{s.mu} 0 0" condim="3"/>
    <body name="chassis" pos="{x} {y} {rb.wheel_radius}" quat="{q[0]} {q[1]} {q[2]} {q[3]}">
      <freejoint name="root"/>
      {inertial(c)}
      <geom name="chassis" type="box" size="{half}" pos="{bo}" friction="0 0 0" priority="1" condim="1"/>
      <body name="caster" pos="{rb.caster_origin[0]} {rb.caster_origin[1]} {rb.caster_origin[2]}">
        {inertial(k)}
        <geom name="caster" type="sphere" size="{rb.caster_radius}" friction="{s.caster_mu} 0 0"
              condim="{caster_condim}" priority="1"/>
      </body>{wheel("right", -rb.half_track)}{wheel("left", rb.half_track)}
    </body>
  </worldbody>{actuators}
</mujoco>
"""

    def step(self, tau_r=0.0, tau_l=0.0):
        if self.dof_wheel is not None:
            self.data.ctrl[0] = tau_r
            self.data.ctrl[1] = tau_l
        self.mj.mj_step(self.model, self.data)
        self.t += self.s.dt

    def settle(self, seconds=0.2):
        for _ in range(int(round(seconds / self.s.dt))):
            self.step(0.0, 0.0)
        self.t = 0.0

    def set_motion(self, v, omega):
        d = self.data
        th = self._theta()
        d.qvel[0:3] = [v * math.cos(th), v * math.sin(th), 0.0]
        d.qvel[3:6] = [0.0, 0.0, omega]          # body frame; body z = world z here
        if self.dof_wheel is not None:
            a, r = self.rb.half_track, self.rb.wheel_radius
            d.qvel[self.dof_wheel[0]] = (v + a * omega) / r
            d.qvel[self.dof_wheel[1]] = (v - a * omega) / r
        self.mj.mj_forward(self.model, d)

    def _theta(self):
        w, x, y, z = self.data.qpos[3:7]
        rot = _quat_wxyz_to_mat(w, x, y, z)
        return math.atan2(rot[1][0], rot[0][0])

    def read(self) -> State:
        mj, m, d = self.mj, self.model, self.data
        qw, qx, qy, qz = d.qpos[3:7].tolist()
        rot = _quat_wxyz_to_mat(qw, qx, qy, qz)
        heading, axle = _planar_frame(rot)
        vq = d.qvel[0:3].tolist()                 # world velocity of the chassis frame origin = Q
        wb = d.qvel[3:6].tolist()                 # body frame
        wheels = [Wheel(), Wheel()]
        points = [[], []]
        caster_n = 0.0
        for ci in range(d.ncon):
            con = d.contact[ci]
            g1, g2 = con.geom1, con.geom2
            mj.mj_contactForce(m, d, ci, self._f6)
            fr = con.frame.reshape(3, 3)
            f = [self._f6[0] * fr[0][k] + self._f6[1] * fr[1][k] + self._f6[2] * fr[2][k]
                 for k in range(3)]
            # mj_contactForce is the force geom1 exerts on geom2 along the normal from 1 to 2;
            # flip it when the robot's geom is geom1
            for gid, sign in ((g2, 1.0), (g1, -1.0)):
                fv = [sign * c for c in f]
                if gid in self.geom_wheel:
                    wh = wheels[self.geom_wheel.index(gid)]
                    points[self.geom_wheel.index(gid)].append(con.pos.tolist())
                    wh.in_contact = True
                    wh.normal += float(fv[2])
                    wh.f_long += float(_dot(fv, heading))
                    wh.f_lat += float(_dot(fv, axle))
                elif gid == self.geom_caster:
                    caster_n += float(fv[2])
        # After mj_step, qpos/qvel are the new state while xpos, cvel, the contacts and their
        # forces belong to the step just taken. Velocities come from qvel (the hub's from the
        # chassis' and the joint's: a revolute joint on a rigid chassis), the hub-to-contact
        # offset from the step's own geometry, the forces are the ones that step applied.
        om = tuple(rot[k][0] * wb[0] + rot[k][1] * wb[1] + rot[k][2] * wb[2] for k in range(3))
        y_axis = (rot[0][1], rot[1][1], rot[2][1])
        for i in range(2):
            wh = wheels[i]
            if self.dof_wheel is not None:
                wh.spin = float(d.qvel[self.dof_wheel[i]])
            yy = -self.rb.half_track if i == 0 else self.rb.half_track
            r_hub = (rot[0][1] * yy, rot[1][1] * yy, rot[2][1] * yy)
            v_hub = tuple(vq[k] + c for k, c in enumerate(_cross(om, r_hub)))
            w_wheel = tuple(om[k] + wh.spin * y_axis[k] for k in range(3))
            hub_then = d.xpos[self.body_wheel[i]].tolist()
            wh.slip_long, wh.slip_lat = _wheel_slip(v_hub, w_wheel,
                                                    _offset(points[i], hub_then, self.rb.wheel_radius),
                                                    heading, axle)
        return State(x=float(d.qpos[0]), y=float(d.qpos[1]),
                     theta=math.atan2(rot[1][0], rot[0][0]),
                     u=_dot(vq, heading), w=_dot(vq, axle), r=om[2], vx=vq[0], vy=vq[1],
                     wheels=wheels, caster_normal=caster_n)


# ============================================================================ PyBullet
class PybulletSim:
    engine = "pybullet"

    def __init__(self, rb: Robot, s: Setup, cone=1, solver_iterations=50):
        import pybullet as p
        self.p = p
        self.rb, self.s = rb, s
        self.cone, self.iterations = cone, solver_iterations
        self.cid = p.connect(p.DIRECT)
        cid = self.cid
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="twmr_cross_")
        with os.fdopen(fd, "w") as f:
            f.write(self.urdf())
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(*gravity_vector(s.slope_deg), physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=s.dt, numSubSteps=0,
                                    numSolverIterations=solver_iterations,
                                    enableConeFriction=cone, physicsClientId=cid)
        self.plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid),
                                       physicsClientId=cid)
        # Bullet multiplies the two bodies' coefficients: ground 1 x robot link mu = mu
        p.changeDynamics(self.plane, -1, lateralFriction=1.0, restitution=0.0,
                         rollingFriction=0.0, spinningFriction=0.0, physicsClientId=cid)
        x, y, th = s.pose
        flags = p.URDF_USE_INERTIA_FROM_FILE
        if s.wheel_shape == "cylinder":
            flags |= p.URDF_USE_IMPLICIT_CYLINDER
        self.rob = p.loadURDF(path, [x, y, rb.wheel_radius], [0, 0, math.sin(th / 2), math.cos(th / 2)],
                              flags=flags, physicsClientId=cid)
        os.unlink(path)
        joints = {p.getJointInfo(self.rob, j, physicsClientId=cid)[1].decode(): j
                  for j in range(p.getNumJoints(self.rob, physicsClientId=cid))}
        self.j_wheel = [joints["right"], joints["left"]]
        self.j_caster = joints["caster"]
        for link, mu in ((-1, 0.0), (self.j_caster, s.caster_mu),
                         (self.j_wheel[0], s.mu), (self.j_wheel[1], s.mu)):
            p.changeDynamics(self.rob, link, lateralFriction=mu, spinningFriction=0.0,
                             rollingFriction=0.0, restitution=0.0, linearDamping=0.0,
                             angularDamping=0.0, jointDamping=0.0, physicsClientId=cid)
        for j in self.j_wheel:
            # a call of its own: mixed with the friction arguments it lands on the wrong link
            # in pybullet 3.2.7. Bullet clamps joint speeds to 100 rad/s by default.
            p.changeDynamics(self.rob, j, maxJointVelocity=1.0e4, physicsClientId=cid)
            if not s.wheels_locked:
                p.setJointMotorControl2(self.rob, j, p.VELOCITY_CONTROL, force=0.0, physicsClientId=cid)
        got = [p.getDynamicsInfo(self.rob, l, physicsClientId=cid)[1]
               for l in (-1, self.j_caster, *self.j_wheel)]
        assert got == [0.0, s.caster_mu, s.mu, s.mu], f"friction not as set: {got}"
        self.com_local = p.getDynamicsInfo(self.rob, -1, physicsClientId=cid)[3]
        self.t = 0.0

    def describe(self):
        par = self.p.getPhysicsEngineParameters(physicsClientId=self.cid)
        return (f"PyBullet {self.p.getAPIVersion()}: dt {par['fixedTimeStep'] * 1e3:g} ms, "
                f"enableConeFriction {self.cone}, "
                f"{par['numSolverIterations']} solver iterations, default ERP/CFM, "
                f"wheels {self.s.wheel_shape}")

    def urdf(self):
        rb, s = self.rb, self.s

        def inertial(b):
            return (f'<inertial><origin xyz="{b.com[0]} {b.com[1]} {b.com[2]}"/><mass value="{b.mass}"/>'
                    f'<inertia ixx="{b.inertia[0]}" iyy="{b.inertia[1]}" izz="{b.inertia[2]}" '
                    f'ixy="0" ixz="0" iyz="0"/></inertial>')

        if s.wheel_shape == "sphere":
            wgeom = f'<origin xyz="0 0 0"/><geometry><sphere radius="{rb.wheel_radius}"/></geometry>'
        else:
            wgeom = (f'<origin xyz="0 0 0" rpy="{math.pi / 2} 0 0"/>'
                     f'<geometry><cylinder radius="{rb.wheel_radius}" length="{rb.wheel_width}"/></geometry>')
        jtype = "fixed" if s.wheels_locked else "continuous"

        def wheel(name, yy):
            return f"""
  <link name="wheel_{name}">{inertial(rb.wheel)}<collision>{wgeom}</collision></link>
  <joint name="{name}" type="{jtype}"><parent link="chassis"/><child link="wheel_{name}"/>
    <origin xyz="0 {yy} 0"/><axis xyz="0 1 0"/></joint>"""

        bo = " ".join(map(str, rb.chassis_box_origin))
        box = " ".join(map(str, rb.chassis_box))
        co = " ".join(map(str, rb.caster_origin))
        return f"""<?xml version="1.0"?>
<robot name="twmr">
  <link name="chassis">{inertial(rb.chassis)}
    <collision><origin xyz="{bo}"/><geometry><box size="{box}"/></geometry></collision></link>
  <link name="caster_link">{inertial(rb.caster)}
    <collision><geometry><sphere radius="{rb.caster_radius}"/></geometry></collision></link>
  <joint name="caster" type="fixed"><parent link="chassis"/><child link="caster_link"/>
    <origin xyz="{co}"/></joint>{wheel("right", -rb.half_track)}{wheel("left", rb.half_track)}
</robot>
"""

    def step(self, tau_r=0.0, tau_l=0.0):
        p = self.p
        if not self.s.wheels_locked:
            p.setJointMotorControlArray(self.rob, self.j_wheel, p.TORQUE_CONTROL,
                                        forces=[tau_r, tau_l], physicsClientId=self.cid)
        p.stepSimulation(physicsClientId=self.cid)
        self.t += self.s.dt

    def settle(self, seconds=0.2):
        for _ in range(int(round(seconds / self.s.dt))):
            self.step(0.0, 0.0)
        self.t = 0.0

    def _q_frame(self):
        """Q's position, the chassis rotation and the world vector from Q to the base COM."""
        p = self.p
        pos, orn = p.getBasePositionAndOrientation(self.rob, physicsClientId=self.cid)
        rot = _quat_wxyz_to_mat(orn[3], orn[0], orn[1], orn[2])
        c = self.com_local
        d = tuple(rot[i][0] * c[0] + rot[i][1] * c[1] + rot[i][2] * c[2] for i in range(3))
        return tuple(pos[i] - d[i] for i in range(3)), rot, d

    def set_motion(self, v, omega):
        p = self.p
        _, rot, d = self._q_frame()
        th = math.atan2(rot[1][0], rot[0][0])
        w = (0.0, 0.0, omega)
        vq = (v * math.cos(th), v * math.sin(th), 0.0)
        wd = _cross(w, d)
        p.resetBaseVelocity(self.rob, [vq[i] + wd[i] for i in range(3)], list(w),
                            physicsClientId=self.cid)
        if self.s.wheels_locked:
            return
        a, r = self.rb.half_track, self.rb.wheel_radius
        for j, spin in zip(self.j_wheel, ((v + a * omega) / r, (v - a * omega) / r)):
            angle = p.getJointState(self.rob, j, physicsClientId=self.cid)[0]
            p.resetJointState(self.rob, j, angle, spin, physicsClientId=self.cid)

    def read(self) -> State:
        p, cid = self.p, self.cid
        q, rot, d = self._q_frame()
        heading, axle = _planar_frame(rot)
        vcom, om = p.getBaseVelocity(self.rob, physicsClientId=cid)
        wd = _cross(om, d)
        vq = tuple(vcom[i] - wd[i] for i in range(3))
        wheels = [Wheel(), Wheel()]
        points = [[], []]
        caster_n = 0.0
        for c in p.getContactPoints(bodyA=self.rob, bodyB=self.plane, physicsClientId=cid):
            link, n, fn = c[3], c[7], c[9]
            # force on A (the robot): normal along contactNormalOnB (B -> A), friction along
            # the two lateral directions (sign checked in selftest: drive -> +heading)
            f = [fn * n[k] + c[10] * c[11][k] + c[12] * c[13][k] for k in range(3)]
            if link in self.j_wheel:
                wh = wheels[self.j_wheel.index(link)]
                # the penetration's midpoint, R + dist/2 from the hub along -normal. Not
                # positionOnA: Bullet keeps a contact point in its manifold while it stays
                # within the breaking threshold, moved with the wheel, so it rolls away from
                # the true contact and reads the spin as slip.
                # The manifold also keeps the points it cached in earlier steps while they are
                # within the breaking threshold, carried round with the wheel and lifted off the
                # ground (0.3-2 mm, no force): only points that carry load locate the contact.
                if fn > 0.0:
                    # stored as (depth below the hub along -n); turned into a point below
                    depth = self.rb.wheel_radius + c[8] / 2
                    points[self.j_wheel.index(link)].append((depth, n))
                wh.in_contact = True
                wh.normal += f[2]
                wh.f_long += _dot(f, heading)
                wh.f_lat += _dot(f, axle)
            elif link == self.j_caster:
                caster_n += f[2]
        # The hub's velocity from the base's and the joint's (a revolute joint on a rigid
        # chassis), not getLinkState's link velocity, which drifted from the base's by 0.2 %
        # of the speed (8 mm/s at 4 m/s) in the traction runs.
        y_axis = (rot[0][1], rot[1][1], rot[2][1])
        for i, j in enumerate(self.j_wheel):
            wh = wheels[i]
            if not self.s.wheels_locked:
                wh.spin = p.getJointState(self.rob, j, physicsClientId=cid)[1]
            yy = -self.rb.half_track if i == 0 else self.rb.half_track
            r_hub = (rot[0][1] * yy, rot[1][1] * yy, rot[2][1] * yy)
            v_hub = tuple(vq[k] + c for k, c in enumerate(_cross(om, r_hub)))
            w_wheel = tuple(om[k] + wh.spin * y_axis[k] for k in range(3))
            if points[i]:
                depth = sum(d for d, _ in points[i]) / len(points[i])
                nrm = points[i][0][1]
                offset = tuple(-depth * nrm[k] for k in range(3))
            else:
                offset = (0.0, 0.0, -self.rb.wheel_radius)
            wh.slip_long, wh.slip_lat = _wheel_slip(v_hub, w_wheel, offset, heading, axle)
        return State(x=q[0], y=q[1], theta=math.atan2(rot[1][0], rot[0][0]),
                     u=_dot(vq, heading), w=_dot(vq, axle), r=om[2], vx=vq[0], vy=vq[1],
                     wheels=wheels, caster_normal=caster_n)

    def close(self):
        self.p.disconnect(physicsClientId=self.cid)


ENGINES = {"mujoco": MujocoSim, "pybullet": PybulletSim}


def make(engine, rb, setup, **options):
    return ENGINES[engine](rb, setup, **options)
