"""The estimator's measurement synchronisation (glider_estimation.synchronizer), without ROS: which imu
samples make a measurement, with which pressure, actuator read-out and GPS fix."""
import numpy as np
import pytest

from glider_estimation.synchronizer import MeasurementSynchronizer
from glider_sim.errors import ConfigError
from glider_sim.sensors import depth_from_pressure

P_ATM, RHO, G = 101325.0, 1025.0, 9.81
RATE = 2.0                          # Hz: tolerance 0.25 s, one measurement per 0.5 s at most
Q = np.array([1.0, 0.0, 0.0, 0.0])


def imu(t):
    """An imu value whose rate carries its time, to tell the samples apart."""
    return Q, np.array([t, 0.0, 0.0]), np.array([0.0, 0.0, -9.81])


def pressure(depth):
    return P_ATM + RHO * G * depth


def actuators(r_px):
    return np.array([r_px, 0.0, 1.0]), np.array([0.001, 0.0, 0.0])


@pytest.fixture
def sync():
    return MeasurementSynchronizer(RATE, P_ATM, RHO, G)


def test_an_imu_sample_makes_one_measurement_once_pressure_and_actuators_have_caught_up(sync):
    assert sync.add("imu", 10.0, imu(10.0)) is None                   # nothing else yet
    assert sync.add("pressure", 10.0, pressure(42.0)) is None          # no actuator read-out yet
    m = sync.add("actuator_states", 10.0, actuators(0.01))
    assert m.t == 10.0 and m.omega[0] == 10.0 and m.gps is None
    assert m.pressure == pressure(42.0) and m.depth == float(depth_from_pressure(pressure(42.0), P_ATM, RHO, G))
    assert m.depth == pytest.approx(42.0)
    np.testing.assert_array_equal(m.actuators, actuators(0.01)[0])
    np.testing.assert_array_equal(m.actuator_rates, actuators(0.01)[1])
    assert sync.add("pressure", 10.3, pressure(43.0)) is None          # the sample is used once
    assert sync.add("actuator_states", 10.3, actuators(0.02)) is None
    m = sync.add("imu", 10.5, imu(10.5))                               # the next one takes the latest of each
    assert m.t == 10.5 and m.pressure == pressure(43.0) and m.actuators[0] == 0.02


def test_pressure_and_actuators_may_be_older_than_the_imu_by_the_tolerance_only(sync):
    sync.add("pressure", 9.75, pressure(10.0))                          # exactly t - 0.25: accepted
    sync.add("actuator_states", 9.7, actuators(0.0))                    # older: waits
    assert sync.add("imu", 10.0, imu(10.0)) is None
    m = sync.add("actuator_states", 10.3, actuators(0.01))              # a newer read-out completes it
    assert m.t == 10.0 and m.actuators[0] == 0.01 and m.pressure == pressure(10.0)
    sync.add("pressure", 10.24, pressure(11.0))
    assert sync.add("imu", 10.5, imu(10.5)) is None                     # pressure 0.26 s old: waits
    assert sync.add("pressure", 10.6, pressure(12.0)).t == 10.5


def test_a_gps_fix_joins_the_measurement_within_the_tolerance(sync):
    sync.add("pressure", 0.0, pressure(0.2))
    sync.add("actuator_states", 0.0, actuators(0.0))
    fixes = {}
    for t_fix, t_imu in ((0.75, 1.0), (1.75, 2.0), (2.7, 3.0), (4.3, 4.0), (4.9, 5.0)):
        sync.add("gps", t_fix, (t_fix, -t_fix))
        sync.add("pressure", t_imu, pressure(0.2))
        sync.add("actuator_states", t_imu, actuators(0.0))
        fixes[t_imu] = sync.add("imu", t_imu, imu(t_imu)).gps
    # 0.25 s either side of the imu stamp counts; 0.3 s does not
    assert fixes == {1.0: (0.75, -0.75), 2.0: (1.75, -1.75), 3.0: None, 4.0: None, 5.0: (4.9, -4.9)}


def test_at_most_one_measurement_per_one_over_the_rate(sync):
    """10 Hz sensors, a 2 Hz estimator: the imu samples 0.5 s apart are used, the ones between dropped."""
    made = []
    for k in range(31):
        t = 0.1 * k
        for name, value in (("pressure", pressure(5.0)), ("actuator_states", actuators(0.0)), ("imu", imu(t))):
            m = sync.add(name, t, value)
            if m is not None:
                made.append(m.t)
    np.testing.assert_allclose(made, [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0], atol=1e-12)
    assert sync.add("imu", 3.0 + 0.49, imu(3.49)) is None                 # too soon after 3.0
    assert sync.add("imu", 3.0 + 0.5, imu(3.5)) is None                  # due, but pressure is 0.5 s old
    assert sync.add("pressure", 3.5, pressure(5.0)) is None              # actuators too
    assert sync.add("actuator_states", 3.5, actuators(0.0)).t == 3.5


def test_stale_inputs_and_a_bad_rate(sync):
    assert sync.stale(0.0, 2.0) == ["imu", "pressure", "actuator_states"]
    sync.add("imu", 1.0, imu(1.0))
    sync.add("pressure", 3.0, pressure(1.0))
    sync.add("actuator_states", 2.5, actuators(0.0))
    assert sync.stale(4.0, 2.0) == ["imu"]                              # gps is never required
    with pytest.raises(ConfigError, match="estimator_rate"):
        MeasurementSynchronizer(0.0, P_ATM, RHO, G)
