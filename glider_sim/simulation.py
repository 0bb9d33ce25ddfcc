"""One simulated glider: plant, state, clock, held set-point and sensors (shared by the CLI and the node).

The physics advances in fixed RK4 steps of ``dt`` with the actuator
set-point held over each step. Sensors are sampled on request; the caller
(the headless loop or the ROS node) decides the rates. NED/FRD, SI units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .actuators import clamp_setpoint
from .flow import Flow
from .integrate import LeftTheColumn, NonFiniteState, Plant
from .model import ACTUATORS, DELTA_R, M_B, MUDOT, POS, QUAT, RDOT_PX, Terms, OMEGA
from .params import GliderParams
from .sensors import SensorSuite
from .water import Water


@dataclass(frozen=True)
class Measurement:
    """What the vehicle's own sensors report (NED/FRD, SI): no position, no velocity."""

    t: float                   # s
    q: np.ndarray              # (4,) attitude NED <- FRD from the AHRS
    omega: np.ndarray          # (3,) gyro, rad/s
    specific_force: np.ndarray  # (3,) accelerometer, m/s^2
    pressure: float            # Pa, absolute
    depth: float               # m, from the pressure
    actuators: np.ndarray      # (4,) measured [r_px (m), mu (rad), m_b (kg, absolute), delta_r (rad)], with
    #                            read-out bias (actuator_bias: the first three; the rudder reads true)
    actuator_rates: np.ndarray  # (4,) [rdot_px, mudot, mdot_b, deltadot_r]
    gps: tuple[float, float] | None  # (north, east) m, only at the surface


class Simulation:
    """A glider in a flow, stepped at fixed ``dt`` (s) from the state ``x0`` (layout in model.py)."""

    def __init__(self, params: GliderParams, flow: Flow, x0: np.ndarray, dt: float,
                 seed: int = 0, zero_noise: bool = False, water: Water | None = None):
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        self.params = params
        self.plant = Plant(params, flow, water)
        self.dt = float(dt)
        self.seed = seed
        self.zero_noise = zero_noise
        self._x0 = self.plant.project(np.array(x0, dtype=float))
        self._actuator_bias = np.append(params.sensors.actuator_bias, 0.0)     # the rudder reads true
        self.reset()

    def reset(self) -> None:
        """Back to the initial state, time 0, the initial actuator positions as set-point, fresh noise."""
        self.t = 0.0
        self.x = self._x0.copy()
        self.setpoint = self.x[ACTUATORS].copy()
        self._terms = self._flow = None
        self.sensors = SensorSuite(self.params.sensors, self.plant.water, seed=self.seed, zero_noise=self.zero_noise)
        self._steps = 0

    def set_setpoint(self, setpoint: np.ndarray) -> np.ndarray:
        """Hold a new set-point [r_px, mu, m_b, delta_r]; returns it clipped to the travel limits."""
        self.setpoint = clamp_setpoint(np.asarray(setpoint, dtype=float), self.params.actuators,
                                       self.params.vehicle)
        self._terms = None
        return self.setpoint

    def step(self, n: int = 1) -> None:
        """Advance ``n`` RK4 steps with the set-point held; on a blow-up (NonFiniteState) or on leaving the
        water column (LeftTheColumn) raises and keeps the last good state (and its time)."""
        try:
            self.x = self.plant.step(self.t, self.x, self.setpoint, self.dt, n)
            self._steps += n
        except (NonFiniteState, LeftTheColumn) as e:
            self.x = e.x
            self._steps += e.steps
            raise
        finally:
            self.t = self._steps * self.dt
            self._terms = self._flow = None

    def terms(self) -> Terms:
        """The model's terms at the current state (flow-relative speed, angles, loads, power...)."""
        if self._terms is None:
            self._terms = self.plant.terms(self.t, self.x, self.setpoint, self.flow_sample())
        return self._terms

    def flow_sample(self):
        """The flow at the CB now (inertial NED): velocity, time derivative, gradient."""
        if self._flow is None:
            self._flow = self.plant.flow.sample(self.x[None, POS], self.t)
        return self._flow

    def measure(self) -> Measurement:
        """Sample every sensor once at the current time."""
        x = self.x
        terms = self.terms()
        q, omega, f = self.sensors.imu(x[QUAT], x[OMEGA], terms.specific_force[0])
        p = float(self.sensors.pressure(x[POS], self.t))
        xdot = terms.xdot[0]
        return Measurement(t=self.t, q=q, omega=omega, specific_force=f, pressure=p,
                           depth=float(self.sensors.depth_from_pressure(p, self.t)),
                           actuators=x[ACTUATORS] + self._actuator_bias,
                           actuator_rates=np.array([x[RDOT_PX], x[MUDOT], xdot[M_B], xdot[DELTA_R]]),
                           gps=self.sensors.gps(x[POS]))
