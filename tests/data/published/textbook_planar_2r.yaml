# A two-link planar elbow arm as a textbook problem states it (Spong et al., Sec. 6.4):
# link lengths l1, l2, masses m1, m2, centres of mass lc1, lc2 from each joint, and the
# moment of inertia I1, I2 of each link about the axis through its centre of mass parallel
# to the joint axis (z) - nothing else. No convention key: standard DH is the default.
name: textbook-2r
description: >-
  Planar elbow arm, l1 = 1, l2 = 0.8 m, m1 = 2, m2 = 1 kg, lc1 = 0.5, lc2 = 0.4 m,
  I1 = 0.2, I2 = 0.05 kg m^2 about z; gravity along -y.
gravity: [0, -9.81, 0]
links:
  - {name: upper, joint: revolute, a: 1.0, mass: 2.0, com: [-0.5, 0, 0], inertia: {zz: 0.2}}
  - {name: fore, joint: revolute, a: 0.8, mass: 1.0, com: [-0.4, 0, 0], inertia: [0, 0, 0.05]}
