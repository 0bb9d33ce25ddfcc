"""Measurement synchronisation: the stamped sensor streams paired into ``Measurement`` objects.

The sensors arrive as separate streams, each sample with the time it was taken (s, its header
stamp): ``imu`` (q NED <- FRD, omega rad/s, specific force m/s^2, body FRD), ``pressure``
(absolute, Pa), ``actuator_states`` ([r_px m, mu rad, m_b kg absolute] and their rates) and
``gps`` ((north, east) m). With the tolerance ``tau = 0.5 / rate`` (s), an imu sample at time t
makes one measurement at t when

- the latest pressure and the latest actuator read-out are not older than ``t - tau``,
- t is at least ``2 tau = 1 / rate`` after the previous measurement's (at most ``rate`` per second),
- it has not made one already;

the measurement carries that pressure (and its depth, ``glider_sim.sensors.depth_from_pressure``
with the nominal vehicle's ``p_atm``, ``rho``, ``g``: the sensor bias is not known), that actuator
read-out, and the latest GPS fix if it lies within ``tau`` of t. Any sample can complete a pending
imu sample, so the check runs after every one.
"""
from __future__ import annotations

import math

from glider_sim.errors import ConfigError
from glider_sim.sensors import depth_from_pressure
from glider_sim.simulation import Measurement

INPUTS = ("imu", "pressure", "actuator_states", "gps")
REQUIRED = INPUTS[:3]                  # every measurement needs these; gps only at the surface


class MeasurementSynchronizer:
    """Keeps the latest stamped sample of each input and says when they make a measurement."""

    def __init__(self, rate: float, p_atm: float, rho: float, g: float):
        """``rate`` (Hz) the most measurements per second; p_atm (Pa), rho (kg/m^3), g (m/s^2) for the depth."""
        if not rate > 0:
            raise ConfigError("estimator_rate", f"must be > 0 Hz, got {rate}")
        self.tolerance = 0.5 / rate
        self.p_atm, self.rho, self.g = p_atm, rho, g
        self.latest = dict.fromkeys(INPUTS)           # name -> (t, value) or None
        self._used_imu, self._t_used = None, -math.inf

    def add(self, name: str, t: float, value) -> Measurement | None:
        """Take one sample of input ``name`` (INPUTS) taken at time t (s); the measurement now due, or None.

        Values: imu ``(q, omega, specific_force)``, pressure ``p``, actuator_states ``(positions,
        rates)``, gps ``(north, east)``, in the units of the module docstring."""
        if name not in INPUTS:
            raise KeyError(f"unknown input {name!r} (known: {', '.join(INPUTS)})")
        self.latest[name] = (t, value)
        return self._due()

    def stale(self, now: float, max_age: float) -> list[str]:
        """The required inputs with no sample yet or none since ``now - max_age`` (s)."""
        return [k for k in REQUIRED if self.latest[k] is None or self.latest[k][0] < now - max_age]

    def _due(self) -> Measurement | None:
        imu, pressure, actuators, gps = (self.latest[k] for k in INPUTS)
        if imu is None or pressure is None or actuators is None or imu is self._used_imu:
            return None
        t, (q, omega, f) = imu
        tolerance = self.tolerance
        if pressure[0] < t - tolerance or actuators[0] < t - tolerance or t < self._t_used + 2 * tolerance:
            return None
        self._used_imu, self._t_used = imu, t
        p = pressure[1]
        fix = gps[1] if gps is not None and abs(gps[0] - t) <= tolerance else None
        return Measurement(t=t, q=q, omega=omega, specific_force=f, pressure=p,
                           depth=float(depth_from_pressure(p, self.p_atm, self.rho, self.g)),
                           actuators=actuators[1][0], actuator_rates=actuators[1][1], gps=fix)
