"""Independent golden values for acego-core tests (OpenCV, SciPy, NumPy).

Run: python3 tests/golden/core_golden.py > tests/golden/core_golden.txt
The Rust tests in core/tests/ hard-code the numbers printed here.
"""
import numpy as np
import cv2
from scipy.spatial.transform import Rotation

np.set_printoptions(precision=17)

print("# projection: K fx=500 fy=450 cx=320 cy=240")
K = np.array([[500.0, 0, 320.0], [0, 450.0, 240.0], [0, 0, 1]])
pts = np.array([[0.1, -0.2, 1.0], [-0.3, 0.25, 2.0], [0.4, 0.3, 0.8]])
bc = np.array([-0.2, 0.05, 0.001, -0.002, 0.01])
uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, bc)
print("brown_conrady", bc.tolist())
for p, q in zip(pts, uv.reshape(-1, 2)):
    print("  ", p.tolist(), "->", repr(q[0]), repr(q[1]))
kb = np.array([0.1, -0.05, 0.01, -0.002])
uvf, _ = cv2.fisheye.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, kb)
print("kannala_brandt", kb.tolist())
for p, q in zip(pts, uvf.reshape(-1, 2)):
    print("  ", p.tolist(), "->", repr(q[0]), repr(q[1]))

print("# rotations (scipy)")
q = [0.1, -0.2, 0.3, 0.9]  # xyzw, not unit
print("quat_xyzw", q, "->", Rotation.from_quat(q).as_matrix().tolist())
e = [0.3, -0.5, 1.2]
print("euler extrinsic xyz", e, "->", Rotation.from_euler("xyz", e).as_matrix().tolist())
print("euler intrinsic XYZ", e, "->", Rotation.from_euler("XYZ", e).as_matrix().tolist())
print("euler extrinsic zyx", e, "->", Rotation.from_euler("zyx", e).as_matrix().tolist())

print("# numpy percentile (linear)")
for arr, qs in [([3.0, 1.0, 2.0], [0, 10, 50, 95, 100]), ([0.5, 7.25, -1.0, 4.0, 4.0, 10.0, 2.5], [5, 33.3, 90, 95])]:
    print(" ", arr, {k: repr(float(np.percentile(arr, k))) for k in qs})

print("# reliability: one source, one hand, two episodes (None = inactive)")
ep1 = [[0, 0, 1], [0.01, 0, 1], [0.02, 0.001, 1], [0.03, 0.001, 1.002], [0.08, 0.001, 1.0], [0.09, 0.0, 1.0]]
ep2 = [[0.1, 0.1, 0.9], None, [0.1, 0.12, 0.9], [0.1, 0.13, 0.91], [0.1, 0.14, 0.92]]

def diffs(ep):
    n = len(ep)
    jump, jerk = [None] * n, [None] * n
    for t in range(n):
        if t >= 1 and ep[t] is not None and ep[t - 1] is not None:
            jump[t] = float(np.linalg.norm(np.subtract(ep[t], ep[t - 1])))
        if 1 <= t < n - 1 and all(ep[k] is not None for k in (t - 1, t, t + 1)):
            jerk[t] = float(np.linalg.norm(np.array(ep[t + 1]) - 2 * np.array(ep[t]) + np.array(ep[t - 1])))
    return jump, jerk

d1, d2 = diffs(ep1), diffs(ep2)
jumps = [x for x in d1[0] + d2[0] if x is not None]
jerks = [x for x in d1[1] + d2[1] if x is not None]
tau_jump, tau_jerk = np.percentile(jumps, 95), np.percentile(jerks, 95)
print("tau_jump", repr(float(tau_jump)), "tau_jerk", repr(float(tau_jerk)))
for name, (jump, jerk) in [("ep1", d1), ("ep2", d2)]:
    q = [max((a or 0) / tau_jump, (b or 0) / tau_jerk) for a, b in zip(jump, jerk)]
    w = [1.0 if x <= 1 else max(0.2, float(np.exp(-1.5 * (x - 1)))) for x in q]
    print(name, "w_step", [repr(x) for x in w])
