"""The browser view on the Python side (armkit.view, armkit.teach, Viewer): its scene and
numbers equal armkit's, its server's safety rules, its errors. The page itself is tested
in a real browser in test_view_browser.py."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import armkit
from armkit.viewer import MissingViewerError, ViewerWarning
from armkit.viewer.server import INSTALL, warn_if_exposed

Q = np.array([0.3, -0.6, 0.9, 0.2, 0.5, -0.4])


def node(v: armkit.Viewer, name: str):
    h = v.server.scene.get_handle_by_name(name)
    assert h is not None, name
    return h


def rotation(wxyz: np.ndarray) -> np.ndarray:
    w, x, y, z = wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module")
def puma():
    with armkit.view("puma560", Q, port=0) as v:
        yield v


def test_import_armkit_imports_no_viser():
    code = "import sys, armkit; print([m for m in ('viser', 'trimesh') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_without_viser_one_line_says_how_to_install_it():
    code = (
        "import sys; sys.modules['viser'] = None\n"
        "import armkit\n"
        "try:\n    armkit.view('puma560')\n"
        "except ImportError as e:\n    print(type(e).__name__, '|', e)\n"
        "from armkit.cli import main\nsys.exit(main(['view', 'puma560']))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == f"MissingViewerError | the browser view needs viser, which is " \
        f"not installed: {INSTALL}"  # fmt: skip
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"armkit: error: the browser view needs viser, which is not installed: {INSTALL}"
    ]
    assert issubclass(MissingViewerError, armkit.ArmkitError)


def test_the_scene_is_posed_by_fk(puma):
    robot = puma.robot
    F = armkit.fk_all(robot, Q)
    for k in range(robot.n + 1):
        h = node(puma, f"/armkit/links/{k}")
        assert np.allclose(h.position, F[k, :3, 3], rtol=0, atol=1e-12), k
        assert np.allclose(rotation(h.wxyz), F[k, :3, :3], rtol=0, atol=1e-12), k
        frame = node(puma, f"/armkit/links/{k}/frame")  # frame {k} rides on link k
        assert np.array_equal(frame.position, np.zeros(3)) and frame.wxyz[0] == 1
    ee = node(puma, f"/armkit/links/{robot.n}/ee")  # the tool frame, on link n
    T_n = node(puma, f"/armkit/links/{robot.n}")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation(T_n.wxyz), T_n.position
    E = np.eye(4)
    E[:3, :3], E[:3, 3] = rotation(ee.wxyz), ee.position
    assert np.allclose(T @ E, armkit.fk(robot, Q), rtol=0, atol=1e-12)


def test_setting_q_moves_the_scene_and_the_readouts(puma):
    q = Q + 0.1
    puma.q = q
    assert np.array_equal(puma.q, q)
    F = armkit.fk_all(puma.robot, q)
    assert np.allclose(node(puma, "/armkit/links/6").position, F[6, :3, 3], rtol=0, atol=1e-12)
    r = puma.readouts()
    J = armkit.jacobian(puma.robot, q)
    assert r.det == pytest.approx(np.linalg.det(J), rel=1e-12)
    assert r.sigma_min == pytest.approx(armkit.singular_values(puma.robot, q)[-1], rel=1e-12)
    assert np.allclose(r.gravity, armkit.gravity_torques(puma.robot, q), rtol=1e-12, atol=0)
    rep = armkit.singularity(puma.robot, q)
    assert r.report.rank == rep.rank and r.report.condition == pytest.approx(rep.condition)
    assert r.report.explain() == rep.explain()
    F = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    puma.wrench = F
    assert np.allclose(puma.readouts().tau, J.T @ F, rtol=1e-12, atol=1e-12)
    assert np.allclose(puma.readouts().tau, armkit.joint_torques(puma.robot, q, F), rtol=1e-12)
    # what the panel shows: the same numbers, full value in data-value
    html = puma._panel.readouts.content
    assert f'data-armkit="det" data-value="{r.det!r}"' in html
    assert f'data-armkit="sigma_min" data-value="{r.sigma_min!r}"' in html
    puma.q = Q
    puma.wrench = np.zeros(6)


def test_show_toggles_the_nodes(puma):
    puma.show(jacobian=True, velocity_ellipsoid=True, force_ellipsoid=True, workspace=True)
    lin = node(puma, "/armkit/jacobian/linear")
    assert lin.visible
    J = armkit.jacobian(puma.robot, Q)
    p = armkit.fk(puma.robot, Q)[:3, 3]
    s = puma._scene.scales.velocity
    assert np.allclose(lin.points[:, 0], p, atol=1e-6)  # float32 on the wire
    assert np.allclose(lin.points[:, 1], p + s * J[:3].T, atol=1e-6)
    vel = node(puma, "/armkit/ellipsoids/velocity")
    sigma = armkit.singular_values(puma.robot, Q, rows="position")
    assert sorted(vel.scale) == pytest.approx(sorted(s * sigma), rel=1e-9)
    cloud = node(puma, "/armkit/workspace")
    assert cloud.visible and len(cloud.points) == 4000
    reach = np.linalg.norm(cloud.points - armkit.fk_all(puma.robot, Q)[0, :3, 3], axis=1)
    assert reach.max() < 1.0  # the PUMA 560 reaches 0.86 m from its shoulder
    puma.show(frames=False)
    assert not node(puma, "/armkit/links/3/frame").visible
    assert not node(puma, "/armkit/links/6/ee").visible
    puma.show(frames=True, jacobian=False, workspace=False)
    assert node(puma, "/armkit/links/3/frame").visible and not lin.visible
    with pytest.raises(armkit.InputError, match="not one of"):
        puma.show(bogus=True)
    with pytest.raises(armkit.InputError, match="no meshes"):
        puma.show(meshes=True)
    with pytest.raises(armkit.InputError, match="True or False"):
        puma.show(frames="yes")


def test_mistakes_are_errors_that_name_them(puma):
    with pytest.raises(armkit.InputError, match="one configuration"):
        puma.q = np.zeros((2, 6))
    with pytest.raises(armkit.InputError):
        puma.q = [0, 0, 0]
    with pytest.raises(armkit.InputError, match="6 finite numbers"):
        puma.wrench = [1, 2, np.nan, 0, 0, 0]
    with pytest.raises(armkit.InputError, match="port must be an integer"):
        armkit.view("puma560", port=-1)
    with pytest.raises(armkit.InputError, match="port must be an integer"):
        armkit.view("puma560", port="8080")
    with pytest.raises(armkit.InputError, match="host must be"):
        armkit.view("puma560", host=None)
    with pytest.raises(armkit.InputError, match="degrees must be"):
        armkit.view("puma560", degrees="no")
    with pytest.raises(armkit.InputError, match="give a Robot"):
        armkit.view(3.5)
    with pytest.raises(armkit.RobotNotFoundError):
        armkit.view("no-such-robot")
    with pytest.raises(armkit.InputError, match="one configuration"):
        armkit.view("puma560", np.zeros((2, 6)))
    assert np.array_equal(puma.q, Q)


def test_a_port_in_use_is_an_error_and_none_asked_takes_the_next():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(armkit.InputError, match=f"port {port} on 127.0.0.1 is in use"):
            armkit.view("planar-2r", port=port)
    with socket.socket() as s:  # the default port taken: the next free one
        try:
            s.bind(("127.0.0.1", 8080))
            s.listen()
        except OSError:
            pass  # taken already, by something else: just as good
        with armkit.view("planar-2r") as v:
            assert v.port > 8080 and v.url == f"http://127.0.0.1:{v.port}"


def test_it_listens_on_loopback_unless_told_and_warns_then():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
            warn_if_exposed(host)
    for host in ("0.0.0.0", "192.168.1.20", "myhost"):
        with pytest.warns(ViewerWarning, match=f"listens on {host}: anyone who can reach"):
            warn_if_exposed(host)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning before the error
        with pytest.raises(armkit.InputError, match=r"cannot listen on no-such-host\.invalid"):
            armkit.view("planar-2r", host="no-such-host.invalid")


def test_close_stops_serving_and_frees_the_port():
    v = armkit.teach("planar-2r", port=0)
    assert repr(v) == f"<armkit view of planar-2r at {v.url}>"
    assert f'src="{v.url}"' in v._repr_html_()
    import urllib.request

    with urllib.request.urlopen(v.url, timeout=10) as page:
        assert page.status == 200 and b"<title>Viser</title>" in page.read()
    import http.client

    for path in ("/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/..%5c..%5cetc/passwd"):
        c = http.client.HTTPConnection("127.0.0.1", v.port, timeout=10)
        c.request("GET", path)
        answer = c.getresponse()
        assert answer.status == 404 and b"root:" not in answer.read(), path  # its page only
        c.close()
    v.close()
    v.close()
    assert v.closed
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", v.port))


def test_a_trajectory_plays_its_samples():
    robot = armkit.load("planar-2r")
    tr = armkit.simulate(robot, [0.5, 0.2], duration=1.0, dt=0.01, method="rk4", friction=False)
    with tr.view(port=0) as v:
        player = v._player
        assert np.array_equal(v.q, tr.q[0])
        player.seek(50)
        assert np.array_equal(v.q, tr.q[50]) and player.time.value == pytest.approx(tr.t[50])
        player.seek(0)
        player.speed = 4.0
        player.play()
        time.sleep(0.1)
        assert player.playing
        deadline = time.monotonic() + 10
        while player.playing and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not player.playing  # 1 s at 4x: over in about 0.25 s
        assert np.array_equal(v.q, tr.q[-1])
        assert player.frames >= 5
    batch = armkit.simulate(robot, [[0.5, 0.2], [0.1, 0.1]], duration=0.1, dt=0.01, method="rk4")
    with pytest.raises(armkit.InputError, match="view one of them"):
        batch.view()


def test_sliders_in_degrees_or_radians_and_metres(puma):
    panel = puma._panel
    assert [s.label for s in panel.sliders[:2]] == ["q1 (deg)", "q2 (deg)"]
    assert panel.sliders[1].value == pytest.approx(np.degrees(Q[1]))
    lo, hi = np.degrees(puma.robot.qlim[1])
    assert (panel.sliders[1].min, panel.sliders[1].max) == pytest.approx((lo, hi))
    panel.units.value = "radians"  # as the page's menu does
    assert panel.sliders[1].label == "q2 (rad)" and panel.sliders[1].value == pytest.approx(Q[1])
    assert panel.sliders[1].max == pytest.approx(puma.robot.qlim[1, 1])
    assert np.array_equal(puma.q, Q)
    panel.units.value = "degrees"
    with armkit.view("stanford", port=0, degrees=False) as v:  # joint 3 is prismatic
        labels = [s.label for s in v._panel.sliders]
        assert labels[:3] == ["q1 (rad)", "q2 (rad)", "q3 (m)"]
        assert v._panel.sliders[2].value == v.q[2]


def test_the_zero_button_moves_the_sliders_too(puma):
    puma._panel.zero._impl.value = True  # a click, as viser hands it on
    puma._panel._zero(None)
    q = np.clip(np.zeros(6), *puma.robot.qlim.T)
    assert np.array_equal(puma.q, q)
    assert [s.value for s in puma._panel.sliders] == pytest.approx(np.degrees(q))
    puma.q = Q
