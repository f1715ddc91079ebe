#!/usr/bin/env python3
"""quadsim example external controller: geometric tracking on SE(3), protocol version 2.

T. Lee, M. Leok and N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
IEEE CDC 2010, in quadsim's Z-up world with thrust along body +z, written from
docs/controller-protocol.md alone. Standard library only: `python3 se3.py` is all it needs.

Version 2 of the protocol gives it what a tracking controller needs and version 1 lacked:
- the attitude as a quaternion (w, x, y, z), body to world, so R is built without guessing an
  Euler convention;
- the setpoint's velocity, acceleration, jerk and yaw rate (feed-forward). The jerk gives the
  desired body rates by differential flatness (Mellinger and Kumar, ICRA 2011).

Every gain derives from the airframe in the `hello` (none is tuned to one vehicle), by the same
rules as quadsim's built-in `geometric`:
- attitude, per body axis i: critically damped, wn_i = min(sqrt(alpha_i / 0.5), 1 / (4 tau),
  1 / (10 dt)) with alpha_i = torque limit / J_i (a 30 deg error uses the whole authority), tau
  the slowest motor's time constant and dt the control period; for yaw also 2 wn_z within the
  gain that keeps 45 deg of phase margin on the rotors' yaw actuator (rotor inertia amplifies
  fast yaw commands);
- position: critically damped, wn_p = 0.25 min(wn_roll, wn_pitch);
- tilt limit min(45 deg, acos(1.1 m g / u1_max)).

Use: `quadsim run figure_eight --set controller.kind=external
--set 'controller.external.command=["python3","controllers/examples/se3.py"]'`, or
`quadsim compare figure_eight --controllers geometric,external:se3=controllers/examples/se3.py`.
Answers a wrench [U1 (N), U2, U3, U4 (N m)] and the desired roll, pitch, yaw as telemetry.
"""
import json
import math
import sys

PROTOCOL = "quadsim-controller"
VERSION = 2
NAME = "se3.py"

# Indices of the version-2 step line (the hello's `step_fields_v2` names them; checked below).
FIELDS = ("x_m", "vx_m_s", "qw", "p_rad_s", "x_ref_m", "yaw_ref_rad", "vx_ref_m_s", "ax_ref_m_s2",
          "jx_ref_m_s3", "yaw_rate_ref_rad_s")


def yaw_rate_gain_limit(hello):
    """The largest yaw-rate gain (1/s) with 45 deg of phase margin on the yaw actuator
    (1 + T_r s) / (1 + tau s) and a loop delay of 1.5 control steps (quadsim's
    `authority::yaw_rate_gain_limit_1_s`)."""
    af = hello["airframe"]
    rotors = af["rotors"]
    dt = hello["control_dt_s"]
    tau = max([r["time_constant_s"] for r in rotors] + [0.0])
    weight = af["mass_kg"] * af["gravity_m_s2"]
    lift = sum(r["thrust_coeff_n_s2"] for r in rotors)
    w0 = math.sqrt(weight / lift) if lift > 0.0 else 0.0
    drag_slope = sum(2.0 * r["torque_coeff_nm_s2"] * w0 for r in rotors)
    inertia = sum(r["inertia_kg_m2"] for r in rotors)
    tr = inertia / drag_slope if drag_slope > 0.0 else 0.0
    if not rotors:
        tau = tr = 0.0
    d = 1.5 * dt

    def excess(w):
        return math.pi / 2 - math.pi / 4 + math.atan(w * tr) - math.atan(w * tau) - w * d

    lo = hi = 1e-6 / d
    while hi < 4.0 / d and excess(hi) > 0.0:
        lo, hi = hi, min(hi * 1.05, 4.0 / d)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if excess(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    w = 0.5 * (lo + hi)
    return w / math.sqrt((1.0 + (w * tr) ** 2) / (1.0 + (w * tau) ** 2))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def normalize(a):
    return scale(1.0 / math.sqrt(dot(a, a)), a)


def rotation(qw, qx, qy, qz):
    """Columns b1, b2, b3 of the body-to-world rotation of the unit quaternion (w, x, y, z)."""
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)),
        (2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)),
        (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)),
    )


class Se3:
    telemetry = ["roll_d[rad]", "pitch_d[rad]", "yaw_d[rad]"]

    def __init__(self, hello):
        names = hello["step_fields_v2"]
        self.ix = {f: names.index(f) for f in FIELDS}
        af = hello["airframe"]
        lim = af["limits"]
        self.m, self.g, self.j = af["mass_kg"], af["gravity_m_s2"], af["inertia_kg_m2"]
        self.u1_min, self.u1_max = lim["u1_min_n"], lim["u1_max_n"]
        self.tau_max = (lim["u2_max_nm"], lim["u3_max_nm"], lim["u4_max_nm"])
        dt = hello["control_dt_s"]
        tau = max([r["time_constant_s"] for r in af["rotors"]] + [0.0])
        wn = []
        for limit, j in zip(self.tau_max, self.j):
            w = min(math.sqrt(limit / j / 0.5), 1.0 / (10.0 * dt))
            if tau > 0.0:
                w = min(w, 1.0 / (4.0 * tau))
            wn.append(w)
        wn[2] = min(wn[2], yaw_rate_gain_limit(hello) / 2.0)
        self.k_r = [w * w for w in wn]
        self.k_w = [2.0 * w for w in wn]
        wp = 0.25 * min(wn[0], wn[1])
        self.k_x, self.k_v = wp * wp, 2.0 * wp
        tilt = min(math.radians(45.0), math.acos(min(1.0, 1.1 * self.m * self.g / self.u1_max)))
        self.tan_tilt = math.tan(tilt)

    def reset(self):
        pass

    def step(self, s):
        ix = self.ix
        p, v = s[ix["x_m"]:ix["x_m"] + 3], s[ix["vx_m_s"]:ix["vx_m_s"] + 3]
        b1, b2, b3 = rotation(*s[ix["qw"]:ix["qw"] + 4])
        omega = s[ix["p_rad_s"]:ix["p_rad_s"] + 3]
        p_d, psi = s[ix["x_ref_m"]:ix["x_ref_m"] + 3], s[ix["yaw_ref_rad"]]
        v_d = s[ix["vx_ref_m_s"]:ix["vx_ref_m_s"] + 3]
        a_d = s[ix["ax_ref_m_s2"]:ix["ax_ref_m_s2"] + 3]
        j_d = s[ix["jx_ref_m_s3"]:ix["jx_ref_m_s3"] + 3]
        psi_dot = s[ix["yaw_rate_ref_rad_s"]]

        # Desired acceleration with gravity (per unit mass), tilt limited.
        a = [-self.k_x * (p[i] - p_d[i]) - self.k_v * (v[i] - v_d[i]) + a_d[i] for i in range(3)]
        a[2] = max(a[2] + self.g, 0.2 * self.g)
        h, h_max = math.hypot(a[0], a[1]), a[2] * self.tan_tilt
        if h > h_max:
            a[0], a[1] = a[0] * h_max / h, a[1] * h_max / h
        u1 = min(max(self.m * dot(a, b3), self.u1_min), self.u1_max)

        # Desired attitude R_d = [b1d b2d b3d] from the thrust direction and the heading.
        b3d = normalize(a)
        b1c = (math.cos(psi), math.sin(psi), 0.0)
        c = cross(b3d, b1c)
        n_c = math.sqrt(dot(c, c))
        b2d = scale(1.0 / n_c, c)
        b1d = cross(b2d, b3d)

        # Desired body rates from the jerk and the yaw rate (flatness), in the desired frame.
        a_n = math.sqrt(dot(a, a))
        wd = [-dot(j_d, b2d) / a_n, dot(j_d, b1d) / a_n, 0.0]
        b3d_dot = add(scale(wd[1], b1d), scale(-wd[0], b2d))
        b1c_dot = (-psi_dot * math.sin(psi), psi_dot * math.cos(psi), 0.0)
        c_dot = add(cross(b3d_dot, b1c), cross(b3d, b1c_dot))
        wd[2] = -dot(b1d, c_dot) / n_c

        # Errors on SO(3): e_R = vee(R_d^T R - R^T R_d) / 2, e_W = W - R^T R_d W_d.
        rd, r = (b1d, b2d, b3d), (b1, b2, b3)
        m_ = [[dot(rd[i], r[j]) for j in range(3)] for i in range(3)]  # R_d^T R
        e_r = (0.5 * (m_[2][1] - m_[1][2]), 0.5 * (m_[0][2] - m_[2][0]), 0.5 * (m_[1][0] - m_[0][1]))
        wd_world = add(add(scale(wd[0], b1d), scale(wd[1], b2d)), scale(wd[2], b3d))
        wd_body = (dot(b1, wd_world), dot(b2, wd_world), dot(b3, wd_world))
        e_w = [omega[i] - wd_body[i] for i in range(3)]

        # Moment: J (-k_R e_R - k_W e_W) + W x J W - J (W x R^T R_d W_d), clamped.
        jw = [self.j[i] * omega[i] for i in range(3)]
        gyro = cross(omega, jw)
        coupling = cross(omega, wd_body)
        u = [u1]
        for i in range(3):
            t = self.j[i] * (-self.k_r[i] * e_r[i] - self.k_w[i] * e_w[i] - coupling[i]) + gyro[i]
            u.append(min(max(t, -self.tau_max[i]), self.tau_max[i]))

        # Telemetry: the Z-Y-X Euler angles of R_d.
        roll_d = math.atan2(b2d[2], b3d[2])
        pitch_d = -math.asin(max(-1.0, min(1.0, b1d[2])))
        yaw_d = math.atan2(b1d[1], b1d[0])
        return u[0], u[1], u[2], u[3], roll_d, pitch_d, yaw_d


def main():
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    hello = json.loads(stdin.readline())
    if hello.get("protocol") != PROTOCOL or VERSION not in hello.get("versions", []):
        sys.exit("%s: needs %s version %d; the simulator speaks %r" % (
            NAME, PROTOCOL, VERSION, hello.get("versions", [hello.get("version")])))
    ctrl = Se3(hello)
    ready = {"type": "ready", "protocol": PROTOCOL, "version": VERSION, "command": "wrench",
             "telemetry": ctrl.telemetry, "name": NAME, "echo_step": True}
    stdout.write((json.dumps(ready) + "\n").encode())
    stdout.flush()
    fmt = "[" + ",".join(["%r"] * (1 + 4 + len(ctrl.telemetry))) + "]\n"
    for line in stdin:
        if line[0] == 0x5B:  # '[': a step
            s = json.loads(line)
            stdout.write((fmt % ((int(s[0]),) + ctrl.step(s))).encode())
            stdout.flush()
        elif json.loads(line).get("type") == "reset":
            ctrl.reset()


if __name__ == "__main__":
    main()
