"""``armkit draw`` and ``armkit demo --pictures``, through real subprocesses."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from clirun import assert_user_error, run, run_json


def test_draw_writes_the_picture_asked_for(tmp_path):
    out = tmp_path / "elbow.png"
    data = run_json("draw", "planar-2r", "--q", "0.3,pi/4", "--ellipsoid", "velocity",
                    "--jacobian", "--size", "320x240", "--out", str(out))  # fmt: skip
    assert data["out"] == str(out) and data["view"] == "2d" and data["size"] == [320, 240]
    assert data["q"] == pytest.approx([0.3, np.pi / 4]) and data["ellipsoid"] == "velocity"
    img = Image.open(out)
    assert img.format == "PNG" and img.size == (320, 240)
    assert np.any(np.asarray(img.convert("RGB")) < 100)  # something drawn
    svg = tmp_path / "puma.svg"
    text = run("draw", "puma560", "--q=0,45,-180,0,45,0", "--deg", "--out", str(svg)).stdout
    assert text.startswith(f"wrote {svg}: puma560 at q = [0.0000, 45.0000, -180.0000")
    assert "3D, 480 x 480 px" in text
    assert 'id="joint-revolute' in svg.read_text()


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--out", "{tmp}/missing/arm.png"], ["--out: output file", "does not exist"]),
        (["--out", "{tmp}/arm.bmp"], ["extension '.bmp'", ".png, .svg, .pdf"]),
        (["--q", "1,2,3"], ["--q needs 2 values for planar-2r"]),
        (["--ellipsoid", "kinetic"], ["invalid choice: 'kinetic'"]),
    ],
)
def test_draw_mistakes_are_one_line_and_exit_2(tmp_path, args, fragments):
    argv = ["draw", "planar-2r", "--q", "0.1,0.2", "--out", str(tmp_path / "ok.png")]
    argv += [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = run(*argv, check=False)
    assert proc.returncode == 2
    assert_user_error(proc, *fragments)
    assert len(proc.stderr.strip().splitlines()) <= 2  # the message and the --help hint
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_demo_writes_the_tours_pictures(tmp_path):
    folder = tmp_path / "tour" / "pictures"  # created, parents too
    out = run("demo", "planar-2r", "--pictures", str(folder)).stdout
    assert "Pictures (armkit.plot)" in out
    names = {"arm.png", "jacobian_columns.png", "force_ellipsoid.png", "singularities.png",
             "workspace.png", "motion.gif", "motion_timeseries.png"}  # fmt: skip
    assert {p.name for p in folder.iterdir()} == names
    for name in names:
        assert name in out
        img = Image.open(folder / name)
        assert img.format == ("GIF" if name.endswith(".gif") else "PNG")
    gif = Image.open(folder / "motion.gif")
    assert gif.n_frames >= 20 and gif.size == (400, 400)
    not_a_folder = tmp_path / "file.txt"
    not_a_folder.write_text("x")
    proc = run("demo", "planar-2r", "--pictures", str(not_a_folder), check=False)
    assert proc.returncode == 2
    assert_user_error(proc, "is a file, not a folder")
