"""Notes §5 backwards: the equations of motion are linear in the links' masses, first
moments and inertias, tau = Y(q, qd, qdd) pi, so measured joint data give them back.

A 6-joint arm (the PUMA 560, with its motors' friction and armature) is simulated along an
excitation trajectory, its torques measured with 1% noise and its encoders with noise of
their own; the base parameters are identified from that log, and the identified model
predicts the torques along a different motion, which it has never seen."""

import sys
import tempfile
from pathlib import Path

import numpy as np

import armkit

puma = armkit.load("puma560")
# the arm as it really is (unknown to the identifier): the PUMA 560 with its motors'
# friction and armature, its links real bodies (the file's link 1 has the textbook tensor
# [0, 0.35, 0], which no body has: half the trace is added to each principal moment)
truth = puma.replace(links=tuple(
    lk.replace(inertia=lk.inertia + 0.5 * np.trace(lk.inertia) * np.eye(3)) for lk in puma.links
))  # fmt: skip
# what one believes before identifying: the right geometry and the motors' data sheet
# (friction), the masses 30% and the inertias 40% off
believed = truth.replace(links=tuple(
    lk.replace(mass=1.3 * lk.mass, inertia=0.6 * lk.inertia) for lk in truth.links
))  # fmt: skip

# 1. An excitation trajectory: Fourier series within the joint limits, chosen so that the
#    stacked base regressor is well conditioned (Swevers et al.)
exc = armkit.excitation_trajectory(truth, duration=8.0, harmonics=4, armature=True,
                                   starts=4, iterations=10)  # fmt: skip
print(f"excitation: {exc.harmonics} harmonics over {exc.duration:g} s; condition number of "
      f"the stacked base regressor {exc.start_condition:.0f} (best random start) -> "
      f"{exc.condition:.0f}")  # fmt: skip

# 2. The real arm follows it under computed torque on the believed model (which is wrong:
#    the PD part takes up the difference); the log is what the encoders and the current
#    sensors give: q with 1e-4 rad of noise, tau with 1% of each joint's range
tr = armkit.simulate(truth, exc.q0, duration=exc.duration, tau=exc.controller(model=believed),
                     method="rk4", dt=1e-3, coulomb_speed=0.0, progress=False)  # fmt: skip
rng = np.random.default_rng(1)
tau_noise = 0.01 * np.abs(tr.tau).max(axis=0)
log = {
    "t": tr.t,
    "q": tr.q + rng.normal(scale=1e-4, size=tr.q.shape),
    "tau": tr.tau + rng.normal(size=tr.tau.shape) * tau_noise,
}
print(f"logged {tr.t.size} samples at 1 kHz; torque noise (1%) per joint: "
      f"{np.round(tau_noise, 3)} N m")  # fmt: skip

# 3. Identify: qd and qdd from q by a zero-phase low-pass at 5 Hz (ten times the highest
#    harmonic: the motion passes, the encoder noise twice differentiated does not) and
#    differences; weighted least squares on the base regressor, then a physically
#    consistent model (a log-Cholesky fit)
found = armkit.identify(believed, log, method="wls", armature=True, cutoff=5.0)
print()
print(found.table())
base = found.base
exact = base.values(armkit.inertial_parameters(truth, friction=True, armature=True))
worst = np.argmax(np.abs(found.beta - exact) / np.maximum(found.std, 1e-12))
print(f"\n{base.count} base parameters of {len(base.parameter_names)}; the estimates are "
      f"within {np.abs(found.beta - exact)[worst] / found.std[worst]:.1f} standard "
      f"deviations of the true ones")  # fmt: skip
for name, text in list(zip(base.names, base.expressions(), strict=True))[:2]:
    print(f"  e.g. {name} = {text}")

# 4. Predict the torques along a different motion and compare with the real arm's
t = np.linspace(0.0, 4.0, 2001)
w = 2 * np.pi * np.array([0.3, 0.45, 0.35, 0.6, 0.5, 0.7])
q = exc.q0 + 0.4 * np.sin(np.outer(t, w))
qd, qdd = 0.4 * w * np.cos(np.outer(t, w)), -0.4 * w * w * np.sin(np.outer(t, w))
measured = armkit.inverse_dynamics(truth, q, qd, qdd)
measured = measured + rng.normal(size=measured.shape) * tau_noise
for label, model_tau in (("identified", found.predict(q, qd, qdd)),
                         ("believed", armkit.inverse_dynamics(believed, q, qd, qdd))):  # fmt: skip
    rms = np.sqrt(np.mean((model_tau - measured) ** 2, axis=0))
    print(f"held-out motion, {label} model: RMS error per joint {np.round(rms, 3)} N m "
          f"({np.round(rms / tau_noise, 2)} x the noise)")  # fmt: skip
rms = np.sqrt(np.mean((found.predict(q, qd, qdd) - measured) ** 2, axis=0))
assert np.all(rms < 2 * tau_noise), rms
print("the identified model predicts the held-out torques within 2x the measurement noise")

robot = found.robot  # physically consistent: every armkit function takes it
text = armkit.dumps(robot)
armkit.loads(text, strict=True)
print("the identified robot loads with strict=True (every link a real body)")

# 5. Measured against predicted, joint by joint
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover - matplotlib is a dependency
    sys.exit(0)
folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="armkit-"))
fig, axes = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
predicted = found.predict(q, qd, qdd)
for j, ax in enumerate(axes.T.ravel()):
    ax.plot(t, measured[:, j], lw=0.6, color="0.6", label="measured")
    ax.plot(t, predicted[:, j], lw=1.0, color="C0", label="identified model")
    ax.set_ylabel(f"tau{j + 1} (N m)")
axes[0, 0].legend(loc="upper right", fontsize=8)
for ax in axes[-1]:
    ax.set_xlabel("t (s)")
fig.suptitle("PUMA 560: torques on a held-out motion, measured and predicted")
fig.tight_layout()
fig.savefig(folder / "identify_prediction.png", dpi=90)
print(f"wrote {folder / 'identify_prediction.png'}")
