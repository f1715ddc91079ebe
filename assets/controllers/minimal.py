import json, sys

hello = json.loads(sys.stdin.readline())
m, g = hello["airframe"]["mass_kg"], hello["airframe"]["gravity_m_s2"]
print(json.dumps({"type": "ready", "protocol": "quadsim-controller", "version": 1,
                  "command": "wrench", "telemetry": []}), flush=True)
for line in sys.stdin:
    if line.startswith("["):
        s = json.loads(line)
        u1 = m * (g + 4.0 * (s[20] - s[5]) - 4.0 * s[8])  # altitude PD only
        print(json.dumps([u1, 0.0, 0.0, 0.0]), flush=True)
