#!/usr/bin/env python3
"""Writes the issue-8 MIMO identification benchmark case into DIR: two 100 s records at 100 Hz of
two inputs (a 0.3-50 rad/s sweep with noise, and white noise) and four outputs, each the sum of
two first-order responses (one per input, Tustin-discretised) plus a little noise; and a case file
estimating all 8 pairs, conditioned on both inputs, each fitted by a 0/1 LOES.
Usage: python3 tests/bench_mimo_case.py DIR   (numpy; seeded, so the files are always the same)."""
import sys, os
import numpy as np

def tustin(num, den, dt, u):
    # First-order num[0] / (den[0] s + den[1]) by the bilinear transform.
    k = 2.0 / dt
    b0 = num[0]; a0 = den[0] * k + den[1]; a1 = -den[0] * k + den[1]
    y = np.zeros_like(u); prev_u = 0.0; prev_y = 0.0
    for n, un in enumerate(u):
        y[n] = (b0 * (un + prev_u) - a1 * prev_y) / a0
        prev_u, prev_y = un, y[n]
    return y

def record(seed, dt=0.01, n=10_000):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    w0, w1, T = 0.3, 50.0, n * dt
    phase = w0 * t + (w1 - w0) * t**2 / (2 * T)
    u1 = np.sin(phase) + rng.normal(0, 0.2, n)
    u2 = rng.normal(0, 1.0, n)
    paths = [([8.0], [1.0, 4.0]), ([3.0], [1.0, 2.0]), ([25.0], [0.2, 1.0]), ([1.0], [0.1, 1.0]),
             ([-4.0], [1.0, 6.0]), ([10.0], [1.0, 10.0]), ([2.0], [0.5, 1.0]), ([-6.0], [1.0, 3.0])]
    ys = [tustin(*paths[2 * j], dt, u1) + tustin(*paths[2 * j + 1], dt, u2) + rng.normal(0, 0.05, n) for j in range(4)]
    return np.column_stack([t, u1, u2] + ys)

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
for k in (1, 2):
    np.savetxt(os.path.join(out, f"mimo{k}.csv"), record(k), delimiter=",", fmt="%.9g", header="t,u1,u2,y1,y2,y3,y4", comments="")
case = ['name = "issue-8 MIMO benchmark"']
for k in (1, 2):
    case += ["[[record]]", f'file = "mimo{k}.csv"']
case += ["[frequency]", "omega_min = 0.5", "omega_max = 50.0", "points = 100"]
for j in range(1, 5):
    for i in (1, 2):
        case += ["[[response]]", f'input = "u{i}"', f'output = "y{j}"', "range = [0.5, 30.0]"]
for j in range(1, 5):
    for i in (1, 2):
        case += ["[[loes]]", f'name = "y{j}/u{i}"', f'responses = ["y{j}/u{i}"]', "num = 0", "den = 1"]
open(os.path.join(out, "case.toml"), "w").write("\n".join(case) + "\n")
