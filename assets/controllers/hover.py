#!/usr/bin/env python3
"""quadsim reference external controller: hover and position hold (protocol version 1).

The simulator starts this program and speaks to it in lock step over stdin and stdout (see
docs/controller-protocol.md): one `hello` line with the airframe, one `ready` line back, then
per control step one line of numbers in and one line of numbers out. Standard library only.

Control law (all gains derived from the airframe in the handshake, none tuned to one vehicle):
- position: critically damped PD in acceleration units, a = wp^2 (r - p) - 2 wp v, with
  wp = 0.25 min(wn_roll, wn_pitch);
- thrust direction: roll and pitch that point the thrust along (a_x, a_y, g + a_z), tilt limited
  to min(30 deg, acos(1.1 m g / u1_max)); U1 = m (g + a_z) / (cos(roll) cos(pitch));
- attitude: critically damped PD per axis, tau_i = J_i (wn_i^2 e_i - 2 wn_i w_i), with
  wn_i = min(sqrt(alpha_i / 0.5), 1 / (4 tau_motor), 1 / (10 dt)) and alpha_i = limit_i / J_i;
  for yaw also wn_z <= z0 / 4, z0 = sum(2 km w_hover) / sum(I_rotor) (rotor-reaction limit).
Answers a wrench [U1 (N), U2, U3, U4 (N m)] and two telemetry values.
"""
import json
import math
import sys

PROTOCOL, VERSION = "quadsim-controller", 1


def natural_frequencies(hello):
    """Attitude natural frequencies (rad/s) per body axis, from the airframe's authority, motor lag
    and the control period."""
    af = hello["airframe"]
    lim = af["limits"]
    tau = max([r["time_constant_s"] for r in af["rotors"]] + [0.0])
    dt = hello["control_dt_s"]
    wn = []
    for limit, j in zip((lim["u2_max_nm"], lim["u3_max_nm"], lim["u4_max_nm"]), af["inertia_kg_m2"]):
        w = min(math.sqrt(limit / j / 0.5), 1.0 / (10.0 * dt))
        if tau > 0.0:
            w = min(w, 1.0 / (4.0 * tau))
        wn.append(w)
    # With rotor inertia, yaw torque made from drag first reacts the wrong way: a right-half-plane
    # zero at z0 = sum(2 km w_hover) / sum(I_rotor). Keep the yaw-rate gain 2 wn_z below z0 / 2.
    n = len(af["rotors"])
    d = sum(2.0 * r["torque_coeff_nm_s2"] * math.sqrt(af["mass_kg"] * af["gravity_m_s2"] / (n * r["thrust_coeff_n_s2"]))
            for r in af["rotors"])
    inertia = sum(r["inertia_kg_m2"] for r in af["rotors"])
    if inertia > 0.0:
        wn[2] = min(wn[2], 0.25 * d / inertia)
    return wn


class Hover:
    telemetry = ["roll_d[rad]", "pitch_d[rad]"]

    def __init__(self, hello):
        af = hello["airframe"]
        lim = af["limits"]
        self.m, self.g, self.j = af["mass_kg"], af["gravity_m_s2"], af["inertia_kg_m2"]
        self.u1_min, self.u1_max = lim["u1_min_n"], lim["u1_max_n"]
        self.tau_max = (lim["u2_max_nm"], lim["u3_max_nm"], lim["u4_max_nm"])
        wn = natural_frequencies(hello)
        self.kr = [w * w for w in wn]
        self.kw = [2.0 * w for w in wn]
        wp = 0.25 * min(wn[0], wn[1])
        self.kp, self.kd = wp * wp, 2.0 * wp
        self.tan_tilt = math.tan(min(math.radians(30.0), math.acos(min(1.0, 1.1 * self.m * self.g / self.u1_max))))

    def reset(self):
        pass

    def acceleration(self, s):
        """Commanded world acceleration (m/s^2) from the step fields `s`."""
        return (
            self.kp * (s[18] - s[3]) - self.kd * s[6],
            self.kp * (s[19] - s[4]) - self.kd * s[7],
            self.kp * (s[20] - s[5]) - self.kd * s[8],
        )

    def step(self, s):
        ax, ay, az = self.acceleration(s)
        roll, pitch, yaw = s[9], s[10], s[11]
        c = self.g + max(az, -0.8 * self.g)
        h = math.hypot(ax, ay)
        if h > c * self.tan_tilt:
            ax, ay = ax * c * self.tan_tilt / h, ay * c * self.tan_tilt / h
        sy, cy = math.sin(yaw), math.cos(yaw)
        fwd, left = ax * cy + ay * sy, -ax * sy + ay * cy
        pitch_d = math.atan2(fwd, c)
        roll_d = math.atan2(-left, math.hypot(fwd, c))
        u1 = self.m * c / max(0.5, math.cos(roll) * math.cos(pitch))
        u1 = min(max(u1, self.u1_min), self.u1_max)
        e_yaw = (s[21] - yaw + math.pi) % (2.0 * math.pi) - math.pi
        errors = (roll_d - roll, pitch_d - pitch, e_yaw)
        u = [u1]
        for i in range(3):
            t = self.j[i] * (self.kr[i] * errors[i] - self.kw[i] * s[12 + i])
            u.append(min(max(t, -self.tau_max[i]), self.tau_max[i]))
        return u[0], u[1], u[2], u[3], roll_d, pitch_d


def serve(make, name):
    """Runs the protocol: handshake, then one answer per step until stdin closes."""
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    hello = json.loads(stdin.readline())
    if hello.get("protocol") != PROTOCOL or hello.get("version") != VERSION:
        sys.exit("%s: unsupported protocol %r version %r" % (name, hello.get("protocol"), hello.get("version")))
    ctrl = make(hello)
    echo = getattr(ctrl, "echo_step", False)
    ready = {"type": "ready", "protocol": PROTOCOL, "version": VERSION, "command": "wrench",
             "telemetry": ctrl.telemetry, "name": name}
    if echo:
        ready["echo_step"] = True
    stdout.write((json.dumps(ready) + "\n").encode())
    stdout.flush()
    loads, step, write, flush = json.loads, ctrl.step, stdout.write, stdout.flush
    fmt = "[" + ",".join(["%r"] * (echo + 4 + len(ctrl.telemetry))) + "]\n"
    for line in stdin:
        if line[0] == 0x5B:  # '[': a step
            s = loads(line)
            # With echo_step, the answer starts with the index of the step it answers.
            write((fmt % (((int(s[0]),) if echo else ()) + step(s))).encode())
            flush()
        elif loads(line).get("type") == "reset":
            ctrl.reset()


if __name__ == "__main__":
    serve(Hover, "hover.py")
