#!/usr/bin/env python3
"""Baseline for benches/external_roundtrip.rs: the same JSON-lines round trip between two plain
Python processes (this driver and assets/controllers/hover.py), steps per second.

    python3 controllers/benches/python_pair.py [STEPS]
"""
import json
import math
import os
import subprocess
import sys
import time

STEPS = int(sys.argv[1]) if len(sys.argv) > 1 else 200000
HERE = os.path.dirname(os.path.abspath(__file__))
CLIENT = os.path.join(HERE, "..", "..", "assets", "controllers", "hover.py")

hello = {
    "type": "hello", "protocol": "quadsim-controller", "version": 1, "control_dt_s": 0.0025,
    "control_rate_hz": 400.0, "params": {},
    "airframe": {"mass_kg": 0.74, "inertia_kg_m2": [0.004, 0.004, 0.0084], "gravity_m_s2": 9.81,
                 "limits": {"u1_min_n": 0.0, "u1_max_n": 14.5, "u2_max_nm": 0.35, "u3_max_nm": 0.35,
                            "u4_max_nm": 78.6},
                 "rotors": [{"time_constant_s": 0.0, "thrust_coeff_n_s2": 2.9842e-5,
                             "torque_coeff_nm_s2": 3.232e-7, "inertia_kg_m2": 6e-5}] * 4},
}
child = subprocess.Popen([sys.executable, CLIENT], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
child.stdin.write((json.dumps(hello) + "\n").encode())
child.stdin.flush()
json.loads(child.stdout.readline())
write, flush, readline, loads = child.stdin.write, child.stdin.flush, child.stdout.readline, json.loads
rates = []
for run in range(3):
    start = time.perf_counter()
    for k in range(STEPS):
        t = k * 0.0025
        s = [k, t, 0.0025, 0.0, 0.0, 1.0 + 0.01 * math.sin(3 * t), 0.0, 0.0, 0.03 * math.cos(3 * t),
             0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 9.81, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        write((json.dumps(s) + "\n").encode())
        flush()
        loads(readline())
    rates.append(STEPS / (time.perf_counter() - start))
    print("run %d: %.0f steps/s" % (run, rates[-1]), file=sys.stderr)
child.stdin.close()
child.wait()
print("python_pair: median %.0f control steps/s over 3 runs of %d" % (sorted(rates)[1], STEPS))
