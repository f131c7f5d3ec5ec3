"""Where ROS users are: the ROS 2 bag of a run read back with PyPI's MCAP packages (``mcap``,
``mcap-ros2-support``) and checked against the run's CSV; a xacro robot expanded by PyPI's
``xacro``."""

import math
import os
import sys
from pathlib import Path

import numpy as np

import twmr

REPO = Path(__file__).resolve().parents[2]


def read_bag(path):
    """Every decoded message by topic: (log time in ns, message)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    topics = {}
    with open(path, "rb") as f:
        # Every chunk's and the data section's CRC checked, the summary and its index read.
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 0
        for schema, channel, message, ros in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            topics.setdefault(channel.topic, []).append((message.log_time, ros))
    return topics


def yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def test_the_bag_decodes_and_its_odometry_is_the_csv_pose(tmp_path):
    result = twmr.run(REPO / "scenes/circle.toml", set={"duration": 5}, out=tmp_path, mcap=True)
    assert result.mcap_path is not None and result.mcap_path.exists()
    c = result.columns
    bag = read_bag(result.mcap_path)
    n = len(c["t"])
    assert n == 251
    for topic in ["/tf", "/odom", "/joint_states", "/cmd_vel", "/wheel_slip",
                  "/wheel_right/contact_wrench", "/wheel_left/contact_wrench"]:
        assert len(bag[topic]) == n, topic

    odom = [m for _, m in bag["/odom"]]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in odom])
    assert np.max(np.abs(stamps - c["t"])) < 1e-9
    assert all(m.header.frame_id == "odom" and m.child_frame_id == "base_link" for m in odom)
    x = np.array([m.pose.pose.position.x for m in odom])
    y = np.array([m.pose.pose.position.y for m in odom])
    heading = np.array([yaw(m.pose.pose.orientation) for m in odom])
    assert np.max(np.abs(x - c["x"])) < 1e-9
    assert np.max(np.abs(y - c["y"])) < 1e-9
    wrapped = np.angle(np.exp(1j * (heading - c["theta"])))
    assert np.max(np.abs(wrapped)) < 1e-9
    assert np.max(np.abs([m.twist.twist.linear.x for m in odom] - c["v"])) < 1e-12

    # /tf: odom -> base_link as /odom has it, and the wheels against base_link.
    tf = [m for _, m in bag["/tf"]]
    last = {t.child_frame_id: t for t in tf[-1].transforms}
    assert last["base_link"].header.frame_id == "odom"
    assert abs(last["base_link"].transform.translation.x - x[-1]) < 1e-12
    assert last["wheel_left_link"].header.frame_id == "base_link"
    # Where the joint holds the wheel: 0.1 m to the left, to the joint's give in the solver
    # (measured 0.34 mm along the axle after 5 s on the circle).
    assert abs(last["wheel_left_link"].transform.translation.y - 0.1) < 1e-3
    static = {t.child_frame_id: t for t in bag["/tf_static"][0][1].transforms}
    caster = static["caster_link"].transform.translation
    assert static["caster_link"].header.frame_id == "base_link"
    assert np.allclose([caster.x, caster.y, caster.z], [-0.22, 0.0, -0.0335], atol=1e-6)

    # The wheel joints, the command, the slip: the CSV's numbers.
    joints = [m for _, m in bag["/joint_states"]]
    assert list(joints[0].name) == ["wheel_right_joint", "wheel_left_joint"]
    assert np.max(np.abs([j.velocity[1] for j in joints] - c["spin_rate_left"])) < 1e-12
    assert np.max(np.abs([j.effort[0] for j in joints] - c["torque_applied_right"])) < 1e-12
    # The joint angle grows as the spin rate integrates (trapezoids at the 50 Hz samples).
    angle = np.array([j.position[1] for j in joints])
    integral = np.concatenate([[0.0], np.cumsum(np.diff(c["t"]) * 0.5 * (c["spin_rate_left"][1:] + c["spin_rate_left"][:-1]))])
    assert np.max(np.abs(angle - integral)) < 0.02 * max(1.0, np.max(np.abs(integral)))
    cmd = [m for _, m in bag["/cmd_vel"]]
    assert np.max(np.abs([m.linear.x for m in cmd] - c["v_d"])) < 1e-12
    assert np.max(np.abs([m.angular.z for m in cmd] - c["omega_d"])) < 1e-12
    slip = [m for _, m in bag["/wheel_slip"]]
    assert [d.size for d in slip[0].layout.dim] == [2, 4]
    assert np.max(np.abs([m.data[0] for m in slip] - c["slip_long_right"])) < 1e-12
    assert np.max(np.abs([m.data[5] for m in slip] - c["slip_lat_left"])) < 1e-12
    wrench = [m for _, m in bag["/wheel_left/contact_wrench"]]
    # Standing on level ground, the normal force is the force's component along base_link's z.
    assert np.max(np.abs([w.wrench.force.z for w in wrench][5:] - c["normal_force_left"][5:])) < 0.05


XACRO_ROBOT = """<?xml version="1.0"?>
<robot name="twmr" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:property name="p" value="$(arg prefix)"/>
  <xacro:property name="wheel_radius" value="0.0635"/>
  <xacro:property name="wheel_width" value="0.025"/>
  <xacro:macro name="cylinder_shape">
    <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
    <geometry><cylinder radius="${wheel_radius}" length="${wheel_width}"/></geometry>
  </xacro:macro>
  <link name="${p}base_link">
    <inertial>
      <origin xyz="-0.05 0 0.0365" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.021333" ixy="0" ixz="0" iyy="0.064267" iyz="0" izz="0.077067"/>
    </inertial>
    <collision>
      <origin xyz="-0.05 0 0.0365" rpy="0 0 0"/>
      <geometry><box size="0.30 0.16 0.08"/></geometry>
    </collision>
  </link>
  <xacro:macro name="wheel" params="side y">
    <link name="${p}wheel_${side}_link">
      <inertial>
        <mass value="1.0"/>
        <inertia ixx="0.0010602" ixy="0" ixz="0" iyy="0.0020161" iyz="0" izz="0.0010602"/>
      </inertial>
      <visual><xacro:cylinder_shape/></visual>
      <collision><xacro:cylinder_shape/></collision>
    </link>
    <joint name="${p}wheel_${side}_joint" type="continuous">
      <parent link="${p}base_link"/>
      <child link="${p}wheel_${side}_link"/>
      <origin xyz="0 ${y} 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit effort="5.0" velocity="30.0"/>
    </joint>
  </xacro:macro>
  <xacro:wheel side="left" y="0.1"/>
  <xacro:wheel side="right" y="${-0.1}"/>
  <link name="${p}caster_link">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.000072" ixy="0" ixz="0" iyy="0.000072" iyz="0" izz="0.000072"/>
    </inertial>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="${p}caster_joint" type="fixed">
    <parent link="${p}base_link"/>
    <child link="${p}caster_link"/>
    <origin xyz="-0.22 0 -0.0335" rpy="0 0 0"/>
  </joint>
</robot>
"""


def test_a_xacro_robot_is_expanded_by_xacro(tmp_path, monkeypatch):
    # pip puts the `xacro` program beside this Python; an activated environment has it on PATH.
    monkeypatch.setenv("PATH", str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    robot = tmp_path / "twmr.urdf.xacro"
    robot.write_text(XACRO_ROBOT)
    names = [
        f"robot.urdf={str(robot)!r}".replace("'", '"'),
        'robot.xacro_args={prefix="my_"}',
        'robot.wheel_left_joint="my_wheel_left_joint"',
        'robot.wheel_right_joint="my_wheel_right_joint"',
        'robot.caster_link="my_caster_link"',
        "duration=3",
    ]
    expanded = twmr.run(REPO / "scenes/circle.toml", set=names, out=tmp_path / "xacro")
    stock = twmr.run(REPO / "scenes/circle.toml", set=["duration=3"], out=tmp_path / "urdf")
    assert expanded.summary["status"] == "completed"
    # The same robot as robots/twmr.urdf (less its visuals): the same run.
    assert np.array_equal(expanded.columns["x"], stock.columns["x"])
    assert np.array_equal(expanded.columns["theta"], stock.columns["theta"])
