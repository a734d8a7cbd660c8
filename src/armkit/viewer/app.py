"""The :class:`Viewer`: a robot (or a simulation) in the browser, served by viser."""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._inputs import as_float_array, joint_array
from ..errors import InputError, brief
from ..ik import ik
from ..model import Robot
from ..trajectory import Trajectory
from ..urdf import UrdfChain
from . import server as servers
from .meshes import Part, stick_parts, visual_parts
from .panel import Panel
from .readouts import Readouts, readouts
from .scene import TOGGLES, Scene, choose_scales, wxyz

Array = NDArray[np.float64]


class Viewer:
    """A view of a robot in the browser, at :attr:`url`, until :meth:`close`.

    Made by :func:`armkit.view`. Read or set :attr:`q` (setting it moves the arm, the
    sliders and the readouts on every open page), :attr:`wrench` likewise; :meth:`show`
    turns parts of the scene on and off; :meth:`wait` serves until Ctrl-C. A context
    manager: ``with armkit.view(robot) as v: ...`` closes it at the end. In Jupyter it
    displays inline, as an iframe of its page.

    Attributes:
        robot: the robot shown.
        url: the page's address (``http://127.0.0.1:8080``).
        server: the ``viser.ViserServer`` (for scenes of your own beside the arm).
        trajectory: the simulation played, or None.
    """

    def __init__(
        self,
        robot: Robot,
        q: Array,
        *,
        visuals: tuple[Any, ...] = (),
        urdf_dir: Path | None = None,
        host: str,
        port: int | None,
        degrees: bool = True,
        trajectory: Trajectory | None = None,
    ):
        self.robot = robot
        self.trajectory = trajectory
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._q = q.copy()
        self._wrench = np.zeros(6)
        self._dragging = False
        r = readouts(robot, self._q, self._wrench)
        size = arm_size(robot, r)
        stick = stick_parts(robot, size)
        meshes = visual_parts(visuals, urdf_dir or Path("."), size) if visuals else []
        self.parts = stick + meshes
        """The pieces of the arm's picture (:class:`~armkit.viewer.meshes.Part`): the stick
        figure's, then the URDF's meshes."""
        scales = choose_scales(robot, r, size)
        self.server = servers.start(host, port, label=f"armkit: {robot.name}")
        try:
            self._scene = Scene(self.server, robot, meshes, stick, r, scales)
            self._panel = Panel(
                self.server, robot, self._q, scales, degrees=degrees, has_meshes=bool(meshes),
                shown=self._scene.shown, on_q=self._page_q, on_toggle=self._page_toggle,
                on_wrench=self._page_wrench, on_ik=self._page_ik,
            )  # fmt: skip
            self._target = self.server.scene.add_transform_controls(
                "/armkit/ik_target", scale=0.25 * size, visible=False,
                wxyz=wxyz(r.T_world_ee[:3, :3]), position=r.T_world_ee[:3, 3],
            )  # fmt: skip
            self._target.on_update(self._page_drag)
            self._camera(r, meshes, size)
            self._player = None
            if trajectory is not None:
                from .player import Player

                self._player = Player(self, trajectory)
            self._show(r)
        except BaseException:
            servers.stop(self.server)
            raise
        self.host = self.server.get_host()
        self.port = self.server.get_port()
        shown = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
        self.url = f"http://{'[' + shown + ']' if ':' in shown else shown}:{self.port}"

    # --------------------------------------------------------------------- public
    @property
    def q(self) -> Array:
        """The joint values shown, ``(n,)`` (rad, m); set it to move the arm."""
        with self._lock:
            return self._q.copy()

    @q.setter
    def q(self, q: ArrayLike) -> None:
        Q, shape = joint_array(self.robot, q)
        if shape != ():
            raise InputError(f"Viewer.q takes one configuration ({self.robot.n},); got shape "
                             f"{np.shape(q)}")  # fmt: skip
        self.set_q(Q[0])

    @property
    def wrench(self) -> Array:
        """The wrench ``F = [f; n]`` of the panel, ``(6,)`` (world axes, at the end
        effector, what the arm exerts); ``tau = J^T F`` is shown beside it."""
        with self._lock:
            return self._wrench.copy()

    @wrench.setter
    def wrench(self, F: ArrayLike) -> None:
        F = as_float_array(F, "Viewer.wrench")
        if F.shape != (6,) or not np.all(np.isfinite(F)):
            raise InputError(f"Viewer.wrench must be 6 finite numbers [fx, fy, fz, nx, ny, nz]; "
                             f"got {brief(F.tolist())}")  # fmt: skip
        with self._lock:
            self._wrench = F.copy()
            self._panel.set_wrench(F)
            self._show(self.readouts())

    def show(self, **toggles: bool) -> Viewer:
        """Turn parts of the scene on or off: ``frames``, ``jacobian``,
        ``velocity_ellipsoid``, ``force_ellipsoid``, ``workspace``, ``meshes``, and
        ``ik`` (the end-effector handle). ``viewer.show(jacobian=True)``."""
        names = (*TOGGLES, "ik")
        for name, on in toggles.items():
            if name not in names:
                raise InputError(f"Viewer.show: {brief(name)} is not one of {', '.join(names)}")
            if not isinstance(on, (bool, np.bool_)):
                raise InputError(f"Viewer.show: {name} must be True or False; got {brief(on)}")
        for name, on in toggles.items():
            box = self._panel.ik_box if name == "ik" else self._panel.toggles.get(name)
            if box is None:
                raise InputError(f"Viewer.show: {self.robot.name} has no meshes to show")
            box.value = bool(on)  # the box's handler does the rest
            if name == "ik":
                self._page_ik(bool(on))
            else:
                self._page_toggle(name, bool(on))
        return self

    def readouts(self) -> Readouts:
        """The numbers the panel shows at the current q."""
        with self._lock:
            return readouts(self.robot, self._q, self._wrench)

    def set_q(self, q: Array) -> Readouts:
        """Move the arm to ``q`` (checked by the caller): scene, sliders, readouts."""
        with self._lock:
            self._q = np.array(q, dtype=float)
            self._panel.set_q(self._q)
            r = readouts(self.robot, self._q, self._wrench)
            self._show(r)
            return r

    def close(self) -> None:
        """Stop serving (the pages stop updating); closing twice does nothing."""
        if self._closed.is_set():
            return
        self._closed.set()
        if self._player is not None:
            self._player.stop()
        servers.stop(self.server)

    @property
    def closed(self) -> bool:
        return self._closed.is_set()

    def wait(self) -> None:
        """Serve until :meth:`close` or Ctrl-C (KeyboardInterrupt, raised after closing)."""
        try:
            while not self._closed.wait(0.2):
                pass
        except KeyboardInterrupt:
            self.close()
            raise

    def open(self) -> None:
        """Open the page in the system's web browser."""
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(self.url,), daemon=True).start()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.closed else f"at {self.url}"
        return f"<armkit view of {self.robot.name} {state}>"

    def _repr_html_(self) -> str:
        """Jupyter: the page inline."""
        return (f'<iframe src="{self.url}" width="100%" height="600" '
                'style="border:1px solid #ccc"></iframe>')  # fmt: skip

    # ------------------------------------------------------------ page -> viewer
    def _page_q(self, q: Array | None) -> None:
        with self._lock:
            if q is None:  # a value the panel refused: the sliders go back
                self._panel.set_q(self._q)
                return
            self._q = q
            self._show(readouts(self.robot, self._q, self._wrench))

    def _page_toggle(self, name: str, on: bool) -> None:
        with self._lock:
            self._scene.show(name, on, readouts(self.robot, self._q, self._wrench))

    def _page_wrench(self, F: Array) -> None:
        with self._lock:
            self._wrench = F
            self._show(readouts(self.robot, self._q, self._wrench))

    def _page_ik(self, on: bool) -> None:
        with self._lock:
            self._target.visible = on
            if on:
                self._place_target(self.readouts())
                self._panel.status.content = (
                    "<div style='font-size:0.8em'>drag the handle: armkit.ik solves for "
                    f"{'the pose' if self.robot.n >= 6 else 'the position'} as it moves</div>"
                )

    def _page_drag(self, event: Any) -> None:
        if self.closed:
            return
        if event.phase == "start":  # (at the start it is on the arm: nothing to solve)
            self._dragging = True
            return
        R_wxyz, p = np.asarray(event.target.wxyz, float), np.asarray(event.target.position, float)
        if not (np.all(np.isfinite(R_wxyz)) and np.all(np.isfinite(p))):
            return
        from viser.transforms import SO3

        T = np.eye(4)
        T[:3, :3] = SO3(R_wxyz / np.linalg.norm(R_wxyz)).as_matrix()
        T[:3, 3] = p
        rows = None if self.robot.n >= 6 else "position"
        with self._lock:
            res = ik(self.robot, T, q0=self._q, rows=rows, restarts=0)
            if res.success:
                self._panel.status.content = (
                    f"<div data-armkit='ik' style='font-size:0.8em'>IK solved in "
                    f"{res.iterations} steps (error {res.error:.1e})</div>"
                )
                self.set_q(res.q)
            else:
                self._panel.status.content = (
                    "<div data-armkit='ik' style='font-size:0.8em;color:#b00'>IK failed: no "
                    f"configuration reaches that pose (error {res.error:.2g}); the arm stays "
                    "where it was</div>"
                )
            if event.phase == "end":  # the handle back on the end effector
                self._dragging = False
                self._place_target(self.readouts())

    # ---------------------------------------------------------------- internals
    def _show(self, r: Readouts) -> None:
        with self.server.atomic():
            self._scene.update(r)
            self._panel.show(r)
            if self._player is None or not self._player.playing:
                self._place_target(r)

    def _place_target(self, r: Readouts) -> None:
        """The IK handle on the end effector (shown, and not being dragged)."""
        if not self._target.visible or self._dragging:
            return
        self._target.wxyz = wxyz(r.T_world_ee[:3, :3])
        self._target.position = r.T_world_ee[:3, 3]

    def _camera(self, r: Readouts, meshes: list[Part], size: float) -> None:
        """Look at the arm from the front right, a little above; light it without viser's
        environment map (an HDR image whose processing takes seconds of software
        rendering on a machine without a GPU, and every frame after it costs 3x)."""
        sc = self.server.scene
        sc.configure_environment_map(None)
        sc.add_light_hemisphere("/armkit/lights/sky", ground_color=(90, 90, 100), intensity=1.5)
        sc.add_light_directional("/armkit/lights/sun", intensity=1.2, position=(2.0, -3.0, 4.0))
        P = [r.frames[:, :3, 3], r.T_world_ee[None, :3, 3]]
        for m in meshes:  # the corners of each mesh's box, in the world
            T = r.frames[m.frame] @ m.T_frame_part
            lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                for z in (lo[2], hi[2])])  # fmt: skip
            P.append(corners @ T[:3, :3].T + T[:3, 3])
        points = np.concatenate(P)
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        size = max(size, 1.2 * float(np.max(np.linalg.norm(points - centre, axis=1))))
        cam = self.server.initial_camera
        eye = centre + size * np.array([0.95, -1.2, 0.65])
        right = np.cross(centre - eye, [0.0, 0.0, 1.0])
        shift = 0.3 * size * right / np.linalg.norm(right)  # the arm left of the panel
        cam.position = tuple(eye + shift)
        cam.look_at = tuple(centre + shift)
        cam.fov = np.radians(50.0)
        cam.up = (0.0, 0.0, 1.0)


def arm_size(robot: Robot, r: Readouts) -> float:
    """A length scale of the arm at ``r`` (m): the bars of its stick figure end to end
    (``Robot.joint_placements``' offsets and the tool), at least 1 mm."""
    pre, post = robot.joint_placements
    bars = (
        np.linalg.norm(pre[:, :3, 3], axis=1).sum() + np.linalg.norm(post[:, :3, 3], axis=1).sum()
    )
    bars += np.linalg.norm(robot.tool[:3, 3]) + np.linalg.norm(r.frames[0, :3, 3])
    return float(max(bars, 1e-3))


def _default_q(robot: Robot) -> Array:
    """0, or the middle of a joint's range where 0 is outside it."""
    lim = robot.qlim
    finite = np.isfinite(lim).all(axis=1)
    mid = np.where(
        finite, 0.5 * (np.where(finite, lim[:, 0], 0) + np.where(finite, lim[:, 1], 0)), 0
    )
    return np.where((lim[:, 0] <= 0) & (0 <= lim[:, 1]), 0.0, mid)


def _source(
    source: Any, tip: str | None, base: str | None
) -> tuple[Robot, tuple[Any, ...], Path | None, Trajectory | None]:
    """(robot, URDF visuals, URDF folder, trajectory) of what ``view`` was given."""
    from ..files import load
    from ..urdf import is_urdf, read_urdf_file

    if isinstance(source, Trajectory):
        if source.robot is None:
            raise InputError("view: this Trajectory has no robot to draw (a loaded one: "
                             "view(robot, ...) is not possible; simulate again)")  # fmt: skip
        if source.batch:
            raise InputError(f"view: a batch of {len(source)} runs; view one of them: tr[0].view()")
        return source.robot, (), None, source
    if isinstance(source, UrdfChain):
        d = Path(source.source).parent if source.source != "<string>" else None
        return source.robot, source.visuals, d, None
    if isinstance(source, Robot):
        return source, (), None, None
    if isinstance(source, (str, os.PathLike)):
        if is_urdf(source):
            chain = read_urdf_file(source, tip=tip, base=base, visuals=True)
            return chain.robot, chain.visuals, Path(source).parent, None
        return load(source, tip=tip, base=base), (), None, None
    raise InputError(
        "view: give a Robot, a Trajectory, a UrdfChain, or what armkit.load takes (a built-in "
        f"robot's name, a robot file or a URDF file); got {brief(source)}"
    )


def view(
    source: Robot | Trajectory | UrdfChain | str | os.PathLike[str],
    q: ArrayLike | None = None,
    *,
    port: int | None = None,
    host: str = "127.0.0.1",
    open_browser: bool = False,
    degrees: bool = True,
    tip: str | None = None,
    base: str | None = None,
) -> Viewer:
    """An interactive view of a robot, or a simulation played, in the browser (viser).

    The page shows the arm (its URDF meshes, or a stick figure), its frames, the
    Jacobian's columns and the velocity and force ellipsoids at the end effector, and the
    workspace; a slider per joint and the numbers at q: ``T_world_ee``, the rank, smallest
    singular value, condition number and manipulability of J with the singularity report
    in words, ``det J``, the gravity torques and ``tau = J^T F`` for a wrench typed in. An
    end-effector handle solves IK as it is dragged. A :class:`~armkit.Trajectory` plays
    with a time slider, play/pause and speed, and its joint and energy curves.

    Args:
        source: a Robot, a Trajectory (``armkit.simulate``), a UrdfChain
            (``armkit.urdf.read_urdf_file(..., visuals=True)``) or what
            :func:`armkit.load` takes; a URDF file is drawn with its visual meshes.
        q: the joint values to start at, ``(n,)`` (default 0, or mid-range where 0 is
            outside a joint's limits).
        port: the port (default: the first free one from 8080; 0: any free one). A port
            asked for that is in use is an error.
        host: the address to listen on; 127.0.0.1 (this machine only) unless you say
            otherwise, with a warning that anyone on that network can see the view.
        open_browser: open the page in the system's browser.
        degrees: revolute sliders in degrees (else radians; the panel switches too).
        tip, base: for a URDF file, the chain (as :func:`armkit.load`).

    Returns:
        The :class:`Viewer`; :meth:`Viewer.close` (or ``with``) stops it.

    Raises:
        MissingViewerError: viser is not installed (``pip install 'armkit[view]'``).
    """
    servers.import_viser()
    host = servers.check_host(host)
    port = servers.check_port(port)
    if not isinstance(degrees, (bool, np.bool_)):
        raise InputError(f"view: degrees must be True or False; got {brief(degrees)}")
    robot, visuals, urdf_dir, trajectory = _source(source, tip, base)
    if q is None:
        q0 = trajectory.q[0] if trajectory is not None else _default_q(robot)
    else:
        Q, shape = joint_array(robot, q)
        if shape != ():
            raise InputError(f"view: q is one configuration ({robot.n},); got shape "
                             f"{np.shape(q)}")  # fmt: skip
        q0 = Q[0]
    v = Viewer(robot, np.array(q0, dtype=float), visuals=visuals, urdf_dir=urdf_dir,
               host=host, port=port, degrees=bool(degrees), trajectory=trajectory)  # fmt: skip
    if open_browser:
        v.open()
    return v


def teach(
    robot: Robot | str | os.PathLike[str], q: ArrayLike | None = None, **options: Any
) -> Viewer:
    """:func:`view` under the Robotics Toolbox's name: a slider per joint, the numbers at q."""
    return view(robot, q, **options)
