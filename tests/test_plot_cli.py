"""``armkit draw`` and ``armkit demo --pictures``, as a user runs them (clirun.run)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clirun import assert_user_error, run
from pixels import picture


def test_draw_writes_the_picture_asked_for(tmp_path):
    out = tmp_path / "elbow.png"
    text = run(
        "draw",
        "planar-2r",
        "--q",
        "20,45",
        "--deg",
        "--ellipsoid",
        "velocity",
        "--jacobian",
        "--size",
        "320x240",
        "--out",
        str(out),
    ).stdout
    assert text.startswith(f"wrote {out}: planar-2r at q = [20.0000, 45.0000], 2D, 320 x 240 px")
    assert "velocity ellipsoid and Jacobian columns at the end effector" in text
    img = picture(out)
    assert img.format == "PNG" and img.size == (320, 240)
    assert np.any(img.rgb < 100)  # something drawn


def test_draw_json_and_svg(tmp_path, capsys):
    """The same command in this process (its output is the subprocess's; see above)."""
    from armkit.cli import main

    svg = tmp_path / "puma.svg"
    assert main(["draw", "puma560", "--q=0,pi/4,-pi,0,pi/4,0", "--out", str(svg), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["out"] == str(svg) and data["view"] == "3d" and data["size"] == [480, 480]
    assert data["q"] == pytest.approx([0, np.pi / 4, -np.pi, 0, np.pi / 4, 0])
    assert data["ellipsoid"] is None and data["jacobian_columns"] is False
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
    names = {
        "arm.png",
        "jacobian_columns.png",
        "force_ellipsoid.png",
        "singularities.png",
        "workspace.png",
        "motion.gif",
        "motion_timeseries.png",
    }
    assert {p.name for p in folder.iterdir()} == names
    for name in names:
        assert name in out
        assert picture(folder / name).format == ("GIF" if name.endswith(".gif") else "PNG")
    gif = picture(folder / "motion.gif")
    assert gif.n_frames >= 20 and gif.size == (400, 400)
    not_a_folder = tmp_path / "file.txt"
    not_a_folder.write_text("x")
    proc = run("demo", "planar-2r", "--pictures", str(not_a_folder), check=False)
    assert proc.returncode == 2
    assert_user_error(proc, "is a file, not a folder")
