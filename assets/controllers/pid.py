#!/usr/bin/env python3
"""quadsim reference external controller: the hover controller of hover.py as a PID (protocol
version 1; see docs/controller-protocol.md). Standard library only.

The position loop gains an integral, a = kp (r - p) + ki int(r - p) - kd v, with the closed-loop
poles of hover.py's PD (a double pole at -wp, wp = 0.25 min(wn_roll, wn_pitch)) and a slower one
at -0.3 wp for the integral: kd = 2.3 wp, kp = 1.6 wp^2, ki = 0.3 wp^3. A constant force error
(a wrong mass, a steady wind) then leaves no offset. The integral
stops while the tilt or the thrust is saturated (conditional anti-windup) and on a `reset`.
Attitude, thrust and the protocol are those of hover.py, with `echo_step` (each answer starts
with the index of the step it answers).
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hover import Hover, serve  # noqa: E402


class Pid(Hover):
    telemetry = ["roll_d[rad]", "pitch_d[rad]", "int_x[m s]", "int_y[m s]", "int_z[m s]"]
    # Answers start with their step's index, so that the simulator catches a desync.
    echo_step = True

    def __init__(self, hello):
        super().__init__(hello)
        wp = self.kd / 2.0
        self.kp, self.ki, self.kd = 1.6 * wp * wp, 0.3 * wp ** 3, 2.3 * wp
        self.dt = hello["control_dt_s"]
        self.reset()

    def reset(self):
        self.integral = [0.0, 0.0, 0.0]

    def acceleration(self, s):
        e = (s[18] - s[3], s[19] - s[4], s[20] - s[5])
        a = [self.kp * e[k] + self.ki * self.integral[k] - self.kd * s[6 + k] for k in range(3)]
        c = self.g + a[2]
        saturated = math.hypot(a[0], a[1]) > max(c, 0.0) * self.tan_tilt or not (
            self.u1_min < self.m * c < self.u1_max)
        if not saturated:
            for k in range(3):
                self.integral[k] += self.dt * e[k]
        return a[0], a[1], a[2]

    def step(self, s):
        return super().step(s) + tuple(self.integral)


if __name__ == "__main__":
    serve(Pid, "pid.py")
