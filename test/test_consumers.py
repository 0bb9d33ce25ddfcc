"""The messages as the consumers a ROS user plugs in read them (REP-103, REP-105, REP-145; robot_localization's
"Preparing your data": sensor_msgs/Imu in the sensor's frame with the orientation in ENU and the
acceleration including gravity, nav_msgs/Odometry with its frames and a covariance for each quantity fused;
navsat_transform's NavSatFix): every field such a consumer reads, from the builders the nodes publish with."""
import math

import numpy as np
import pytest

from glider_sim.frames import euler_to_quat
from glider_sim.geodesy import local_from_geodetic
from glider_sim.ros import convert as rc
from glider_sim.sensors import SensorSuite
from glider_sim.params import GliderParams
from glider_sim.water import column_of

pytestmark = pytest.mark.unit
P = GliderParams()


def covariance(values, n: int) -> np.ndarray:
    c = np.reshape(values, (n, n))
    assert np.allclose(c, c.T) and np.all(np.linalg.eigvalsh(c) >= -1e-15), c
    return c


def test_the_imu_is_what_robot_localization_reads():
    """A glider at rest heading north, level: frame base_link (FLU), orientation in ENU (REP-103: yaw 0 is
    east, so heading north is yaw +90 deg), normalised; angular rate zero; the acceleration +9.81 m/s^2 up
    (gravity included, as imu0_remove_gravitational_acceleration expects); three positive covariances."""
    q = euler_to_quat(0.0, 0.0, 0.0)                   # NED <- FRD: level, heading north
    sensors = SensorSuite(P.sensors, column_of(P.vehicle), zero_noise=True)
    msg = rc.imu_msg(12.5, q, np.zeros(3), np.array([0.0, 0.0, -9.81]), sensors.imu_covariances(), "enu")
    assert msg.header.frame_id == "base_link" and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 5 * 10 ** 8)
    o = msg.orientation
    assert math.isclose(o.x ** 2 + o.y ** 2 + o.z ** 2 + o.w ** 2, 1.0)
    yaw = math.degrees(math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y ** 2 + o.z ** 2)))
    assert yaw == pytest.approx(90.0) and abs(o.x) < 1e-12 and abs(o.y) < 1e-12
    assert (msg.linear_acceleration.x, msg.linear_acceleration.y) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert msg.linear_acceleration.z == pytest.approx(9.81)
    for field in ("orientation_covariance", "angular_velocity_covariance", "linear_acceleration_covariance"):
        c = covariance(getattr(msg, field), 3)
        assert c[0, 0] != -1.0 and np.all(np.diag(c) > 0), field             # provided, each of them


def test_the_odometries_name_their_frames_and_say_what_they_provide():
    """ground_truth/odom: map -> base_link, exact (zero covariances); navigation/odom: map -> base_link, the
    pose's covariance the horizontal variance twice and the depth's, its twist not provided (covariance[0]
    -1, REP-145), so a filter fuses its pose alone."""
    x = np.zeros(20)
    x[3] = 1.0
    truth = rc.odometry_msg(3.0, x, "enu")
    assert (truth.header.frame_id, truth.child_frame_id) == ("map", "base_link")
    assert not np.any(truth.pose.covariance) and not np.any(truth.twist.covariance)
    own = rc.navigation_odom_msg(3.0, np.array([100.0, -50.0, 12.0]), (7.0, 0.1), euler_to_quat(0.0, 0.2, 1.0), "enu")
    assert (own.header.frame_id, own.child_frame_id) == ("map", "base_link")
    assert (own.pose.pose.position.x, own.pose.pose.position.y, own.pose.pose.position.z) == (-50.0, 100.0, -12.0)
    c = covariance(own.pose.covariance, 6)
    assert np.allclose(np.diag(c)[:3], [49.0, 49.0, 0.01])
    assert own.twist.covariance[0] == rc.NOT_PROVIDED


def test_a_fix_is_what_navsat_transform_reads():
    """gps: a fix (status >= 0, GPS service), latitude and longitude of the position about the origin, the
    altitude of the sea surface, a diagonal covariance known."""
    msg = rc.navsat_msg(1.0, 54.2, 7.9, 4.0, "enu")
    assert msg.status.status >= 0 and msg.status.service == msg.status.SERVICE_GPS
    assert (msg.latitude, msg.longitude, msg.altitude) == (54.2, 7.9, 0.0)
    assert msg.position_covariance_type == msg.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert np.allclose(covariance(msg.position_covariance, 3), 4.0 * np.eye(3))
    assert np.allclose(local_from_geodetic(msg.latitude, msg.longitude, 54.2, 7.9), (0.0, 0.0))
