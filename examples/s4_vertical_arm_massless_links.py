"""A course problem (notes §4.2): a three-link arm in a vertical plane, its links
massless, holds a 2 kg mass at its tip. What torques hold it, and how heavy a mass can it
hold when each joint gives at most 20 N m?

The arm as a student types it: links of 1 m, 1 m and 0.5 m along x (standard DH, every
joint about z), no masses, and at first no gravity: armkit's default is [0, 0, -9.81],
which for an arm drawn in the x-y plane points along every joint axis and does no work.
armkit says so (once); the arm's plane is vertical, so its gravity is -y.

Run: python examples/s4_vertical_arm_massless_links.py
"""

import warnings

import numpy as np

import armkit

links = [dict(a=1.0), dict(a=1.0), dict(a=0.5)]  # no mass: massless links
q = np.radians([30.0, 20.0, -40.0])
m = 2.0

arm = armkit.Robot.from_dh(links, convention="standard", name="vertical 3R")
with warnings.catch_warnings(record=True) as said:
    warnings.simplefilter("always")
    tau = armkit.payload_torques(arm, q, m)
print(f"with the default gravity: tau = {tau} N m, and armkit says:")
print(f"  {said[0].category.__name__}: {said[0].message}")
assert np.all(tau == 0) and issubclass(said[0].category, armkit.ModelWarning)

arm = arm.replace(gravity=[0.0, -9.81, 0.0])  # the plane x-y is vertical: gravity is -y
tau = armkit.payload_torques(arm, q, m)
print(f"\nq = {np.degrees(q)} deg, a {m} kg mass at the tip, gravity -y:")
print(f"  the torques that hold it: tau = {np.round(tau, 4)} N m")
tip = armkit.fk(arm, q)[:3, 3]
print(f"  the tip is at x = {tip[0]:.4f} m: joint 1 holds m g x = {m * 9.81 * tip[0]:.4f} N m")

with warnings.catch_warnings(record=True) as said:
    warnings.simplefilter("always")
    own = armkit.gravity_torques(arm, q)
print(f"\nthe arm's own weight: g(q) = {own} N m ({said[0].message})")

cap = armkit.payload_capacity(arm, q, tau_max=20.0)  # one limit for every joint
print(f"\nwith |tau_i| <= 20 N m the arm holds at most {cap.value:.4f} kg, limited by joint "
      f"{cap.limiting_joint}")  # fmt: skip
print(f"  ({cap.note})")
print(f"  the torques then: {np.round(cap.tau, 4)} N m")
assert cap.limiting_joint == 1 and abs(cap.tau[0] - 20.0) < 1e-9
