# The Robotics Toolbox for Python's Stanford arm (models/DH/Stanford.py); see README.md here.
name: rtb-stanford
description: >-
  Stanford arm (RRPRRR) as the Robotics Toolbox for Python models it: standard DH, the
  prismatic joint 3 with theta = -90 deg, Paul's inertias (link 5: I = [0.003, 0.0004, 0],
  not that of a real body) and the reflected armature.
sources:
  - "P. Corke, Robotics Toolbox for Python, src/roboticstoolbox/models/DH/Stanford.py, commit a9ed8d45e92aa221f85955406825e6a272151ece"
  - "R. P. Paul, Robot Manipulators: Mathematics, Programming and Control, MIT Press 1981, Tables 6.5, 6.6"
convention: standard
angles: degrees
links:
  - {name: link1, joint: revolute, d: 0.412, a: 0, alpha: -90, qlim: [-170, 170],
     mass: 9.29, com: [0, 0.0175, -0.1105], inertia: [0.276, 0.255, 0.071], armature: 0.953}
  - {name: link2, joint: revolute, d: 0.154, a: 0, alpha: 90, qlim: [-170, 170],
     mass: 5.01, com: [0, -1.054, 0], inertia: [0.108, 0.018, 0.100], armature: 2.193}
  - {name: link3, joint: prismatic, theta: -90, a: 0.0203, alpha: 0, qlim: [12*0.0254, 50*0.0254],
     mass: 4.25, com: [0, 0, -6.447], inertia: [2.51, 2.51, 0.006], armature: 0.782}
  - {name: link4, joint: revolute, d: 0, a: 0, alpha: -90, qlim: [-170, 170],
     mass: 1.08, com: [0, 0.092, -0.054], inertia: [0.002, 0.001, 0.001], armature: 0.106}
  - {name: link5, joint: revolute, d: 0, a: 0, alpha: 90, qlim: [-90, 90],
     mass: 0.630, com: [0, 0.566, 0.003], inertia: [0.003, 0.0004, 0], armature: 0.097}
  - {name: link6, joint: revolute, d: 0, a: 0, alpha: 0, qlim: [-170, 170],
     mass: 0.51, com: [0, 0, 1.554], inertia: [0.013, 0.013, 0.0003], armature: 0.020}
