"""The robot description and the joints' TF (glider_sim.ros.robot) agree: the transforms the simulator sends
for the moving mass and the rudder are those robot_state_publisher would compute from the URDF's joints at
actuator_states' positions; the fixed joints (a vehicle without a rudder: its rudder too) go on /tf_static."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from glider_sim.params import GliderParams
from glider_sim.ros.robot import JointTransforms, fixed_joints, urdf

pytestmark = pytest.mark.unit


def rotation(q) -> np.ndarray:
    """The rotation matrix of a geometry_msgs Quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def about(axis, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def joints_of(description: str) -> dict:
    """{joint name: (type, parent, child, axis or None, origin xyz)} of a URDF."""
    out = {}
    for j in ET.fromstring(description).iter("joint"):
        axis, origin = j.find("axis"), j.find("origin")
        out[j.get("name")] = (j.get("type"), j.find("parent").get("link"), j.find("child").get("link"),
                              None if axis is None else np.array(axis.get("xyz").split(), float),
                              np.zeros(3) if origin is None else np.array(origin.get("xyz").split(), float))
    return out


@pytest.mark.parametrize("convention, body", [("enu", "base_link"), ("ned", "base_link_frd")])
def test_joint_transforms_are_the_urdf_joints_at_the_actuator_positions(convention, body):
    """r_px along the prismatic joint's axis, mu about the revolute one's, the rudder about its joint's axis
    at its origin: what robot_state_publisher gives for the URDF at these positions."""
    params = GliderParams().replace({"rudder_max": 0.5})
    joints = joints_of(urdf(params, convention, prefix="g1/"))
    tf = JointTransforms(params, convention, lambda name: "g1/" + name)
    r_px, mu, delta = 0.012, -0.4, 0.3
    carriage, mass, rudder = tf.fill(Time(sec=7, nanosec=5), [r_px, mu, 1.2, delta])
    for tr, name in ((carriage, "moving_mass_position"), (mass, "moving_mass_roll"), (rudder, "rudder_angle")):
        kind, parent, child, axis, origin = joints[name]
        assert (tr.header.frame_id, tr.child_frame_id) == (parent, child) and (tr.header.stamp.sec, tr.header.stamp.nanosec) == (7, 5)
        t = tr.transform.translation
        if kind == "prismatic":
            assert np.allclose([t.x, t.y, t.z], origin + r_px * axis, atol=1e-15) and np.allclose(rotation(tr.transform.rotation), np.eye(3))
        else:
            assert kind == "revolute"
            assert np.allclose([t.x, t.y, t.z], origin, atol=1e-15)
            assert np.allclose(rotation(tr.transform.rotation), about(axis, mu if name == "moving_mass_roll" else delta), atol=1e-12)
    assert joints["moving_mass_position"][1] == "g1/" + body


@pytest.mark.parametrize("rudder_max", [0.0, 0.5])
def test_every_joint_is_fixed_on_tf_static_or_moving_on_tf(rudder_max):
    """The URDF's fixed joints (the static TF: sensors, wings and a vehicle's rudder if it has none) and the
    moving ones (JointTransforms) together are every joint but none twice; a rudder is moving only where
    the vehicle has one."""
    params = GliderParams().replace({"rudder_max": rudder_max})
    joints = joints_of(urdf(params))
    static = {child: (parent, xyz) for parent, child, xyz in fixed_joints(urdf(params))}
    moving = {tr.child_frame_id: tr.header.frame_id for tr in
              JointTransforms(params, "enu", lambda name: name).fill(Time(), [0.0, 0.0, 0.0, 0.2])}
    assert static.keys().isdisjoint(moving) and static.keys() | moving.keys() == {j[2] for j in joints.values()}
    assert ("rudder" in moving) == (rudder_max > 0)
    for kind, parent, child, _, origin in joints.values():
        assert (kind == "fixed") == (child in static)
        if kind == "fixed":
            assert static[child][0] == parent and np.allclose(static[child][1], origin)
