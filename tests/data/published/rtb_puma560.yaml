# The Robotics Toolbox for Python's PUMA 560 (models/DH/Puma560.py); see README.md here.
name: rtb-puma560
description: >-
  PUMA 560 as the Robotics Toolbox for Python models it: standard DH with the pedestal
  (d1 = 26.45 inch), the published inertias (link 1 massless, I = [0, 0.35, 0]; link 3
  Izz = 0.0125, both not those of a real body), motor inertia and friction reflected to
  the joints.
sources:
  - "P. Corke, Robotics Toolbox for Python, src/roboticstoolbox/models/DH/Puma560.py, commit a9ed8d45e92aa221f85955406825e6a272151ece"
  - "P. Corke, B. Armstrong-Helouvry, A search for consensus among model parameters reported for the PUMA 560 robot, Proc. IEEE ICRA 1994"
convention: standard
angles: degrees
links:
  - {name: link1, joint: revolute, d: 26.45*0.0254, a: 0, alpha: 90, qlim: [-160, 160],
     mass: 0, com: [0, 0, 0], inertia: [0, 0.35, 0],
     armature: 200e-6*62.6111**2, viscous: 1.48e-3*62.6111**2, coulomb: 62.6111*(0.395+0.435)/2}
  - {name: link2, joint: revolute, d: 0, a: 0.4318, alpha: 0, qlim: [-110, 110],
     mass: 17.4, com: [-0.3638, 0.006, 0.2275], inertia: [0.13, 0.524, 0.539],
     armature: 200e-6*107.815**2, viscous: 0.817e-3*107.815**2, coulomb: 107.815*(0.126+0.071)/2}
  - {name: link3, joint: revolute, d: 0.15005, a: 0.0203, alpha: -90, qlim: [-135, 135],
     mass: 4.8, com: [-0.0203, -0.0141, 0.070], inertia: [0.066, 0.086, 0.0125],
     armature: 200e-6*53.7063**2, viscous: 1.38e-3*53.7063**2, coulomb: 53.7063*(0.132+0.105)/2}
  - {name: link4, joint: revolute, d: 0.4318, a: 0, alpha: 90, qlim: [-266, 266],
     mass: 0.82, com: [0, 0.019, 0], inertia: [1.8e-3, 1.3e-3, 1.8e-3],
     armature: 33e-6*76.0364**2, viscous: 71.2e-6*76.0364**2, coulomb: 76.0364*(11.2e-3+16.9e-3)/2}
  - {name: link5, joint: revolute, d: 0, a: 0, alpha: -90, qlim: [-100, 100],
     mass: 0.34, com: [0, 0, 0], inertia: [0.3e-3, 0.4e-3, 0.3e-3],
     armature: 33e-6*71.923**2, viscous: 82.6e-6*71.923**2, coulomb: 71.923*(9.26e-3+14.5e-3)/2}
  - {name: link6, joint: revolute, d: 0, a: 0, alpha: 0, qlim: [-266, 266],
     mass: 0.09, com: [0, 0, 0.032], inertia: [0.15e-3, 0.15e-3, 0.04e-3],
     armature: 33e-6*76.686**2, viscous: 36.7e-6*76.686**2, coulomb: 76.686*(3.96e-3+10.5e-3)/2}
