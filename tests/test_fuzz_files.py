"""Robot files (YAML and URDF) as a hostile or careless author writes them: hypothesis
mutations of real files, and the denial-of-service files of issue 11 measured in a fresh
process (time, memory, the length of the message)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from fuzzing import Bad, attempt, check_finite

DATA = Path(__file__).parent / "data"
YAML_FILES = sorted(armkit.robots.directory.glob("*.yaml")) + sorted(
    (DATA / "published").glob("*.yaml")
)
URDF_TEXT = (DATA / "urdf" / "panda.urdf").read_text()

JUNK = [
    "nan",
    ".nan",
    ".inf",
    "-.inf",
    "1e999",
    "(-8)**(1/3)",
    "inf-inf",
    "'abc'",
    "true",
    "null",
    "~",
    "[1, 2]",
    "{a: 1}",
    "9" * 400,
    "10**400",
    "&x 1",
    "*x",
    "*nope",
    "!!binary aGk=",
    "!!python/object:os.system",
    "!!set {a}",
    "2020-01-01",
    "0x1F",
    "1_000",
    "''",
    "pi/0",
    "1e308*10",
    "-0",
    "\u00e9",
    "\t",
    "[[[[[[1]]]]]]",
    "{zz: 0.35}",
    "[0, 0, 0.35]",
    "[-1, 0, 0]",
    "[[1, 2, 3], [4, 5, 6], [7, 8, 9]]",
    "revolute",
    "prismatic",
    "modified",
]
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?(?![\w.])")


def _use(robot: armkit.Robot) -> None:
    """What a user does next with a robot a file gave: it must work or say why."""
    check_finite("loaded robot", robot)
    q = robot.random_q(seed=1)
    for fn in (armkit.fk, armkit.jacobian):
        kind, out = attempt(fn.__name__, fn, robot, q)
        if kind == "ok":
            check_finite(fn.__name__, out)
    if robot.has_inertia:
        kind, out = attempt("mass_matrix", armkit.mass_matrix, robot, q)
        if kind == "ok":
            check_finite("mass_matrix", out)


@st.composite
def mutated_yaml(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(YAML_FILES)).read_text()
    for _ in range(draw(st.integers(1, 3))):
        lines = text.splitlines(keepends=True)
        how = draw(
            st.sampled_from(["number", "number", "line", "dup", "cut", "char", "key", "convention"])
        )
        if how == "number":
            spots = list(NUMBER.finditer(text))
            if spots:
                m = draw(st.sampled_from(spots))
                text = text[: m.start()] + draw(st.sampled_from(JUNK)) + text[m.end() :]
        elif how == "line" and lines:
            del lines[draw(st.integers(0, len(lines) - 1))]
            text = "".join(lines)
        elif how == "dup" and lines:
            i = draw(st.integers(0, len(lines) - 1))
            lines.insert(i, lines[i])
            text = "".join(lines)
        elif how == "cut":
            text = text[: draw(st.integers(0, len(text)))]
        elif how == "char":
            i = draw(st.integers(0, len(text)))
            c = draw(
                st.sampled_from(
                    ["\x00", "\ufeff", "\udcff", "\x1b", "{", "[", ":", "&a", "*a", "\n  "]
                )
            )
            text = text[:i] + c + text[i:]
        elif how == "key":
            text = (
                draw(
                    st.sampled_from(
                        [
                            "strict: true\n",
                            "strict: yes\n",
                            "units: mm\n",
                            "name: [a]\n",
                            "angles: grad\n",
                        ]
                    )
                )
                + text
            )
        else:
            text = re.sub(
                r"convention: \w+",
                draw(
                    st.sampled_from(
                        ["convention: modified", "convention: general", "", "convention: Standard"]
                    )
                ),
                text,
            )
    return text


@settings(max_examples=150, deadline=None)
@given(text=mutated_yaml())
def test_mutated_robot_files_load_or_say_why(text):
    kind, out = attempt("loads", armkit.loads, text, "arm.yaml")
    if kind == "error":
        msg = str(out)
        assert msg.startswith("arm.yaml") or "strict" in msg, msg
        return
    _use(out)


@st.composite
def mutated_urdf(draw: st.DrawFn) -> str:
    text = URDF_TEXT
    for _ in range(draw(st.integers(1, 3))):
        how = draw(st.sampled_from(["value", "value", "element", "dup", "cut", "entity"]))
        spots = list(re.finditer(r"<(inertia|origin|axis|limit|mass|parent|child)[^>]*/>", text))
        if how == "value":
            spots = list(re.finditer(r'="([^"]*)"', text))
            if not spots:
                continue
            m = draw(st.sampled_from(spots))
            junk = draw(
                st.sampled_from(
                    [
                        "nan",
                        "inf",
                        "-1",
                        "1e308 1e308 1e308",
                        "",
                        "a b c",
                        "0 0",
                        "1e-320",
                        "revolute",
                        "fixed",
                        "floating",
                        "panda_link0",
                        "\u00e9",
                        "&amp;",
                    ]
                )
            )
            text = text[: m.start(1)] + junk + text[m.end(1) :]
        elif how == "element" and spots:
            m = draw(st.sampled_from(spots))
            text = text[: m.start()] + text[m.end() :]
        elif how == "dup" and spots:
            m = draw(st.sampled_from(spots))
            text = text[: m.end()] + m.group(0) + text[m.end() :]
        elif how == "cut":
            text = text[: draw(st.integers(0, len(text)))]
        elif how == "entity":
            text = '<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">]>\n' + text
    return text


@settings(max_examples=80, deadline=None)
@given(text=mutated_urdf(), tip=st.sampled_from([None, "panda_hand_tcp", "panda_link7", "nope"]))
def test_mutated_urdf_files_load_or_say_why(text, tip):
    kind, out = attempt("loads_urdf", armkit.loads_urdf, text, "p.urdf", tip=tip)
    if kind == "ok":
        _use(out)


# ------------------------------------------------------------------- denial of service
def _laughs(field: str, depth: int = 9) -> str:
    """Nested aliases ("billion laughs") inside a field of link 1: 10**9 values."""
    lines = ["convention: standard", "links:", "  - joint: revolute"]
    lines.append(f"    {field}: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]")
    for k in range(1, depth):
        lines.append(f"    x{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]")
    lines.append(f"    com: *l{depth - 1}")
    return "\n".join(lines) + "\n"


def _links_alias() -> str:
    text = "big: &big [" + ", ".join(["{joint: revolute, a: 1}"] * 50) + "]\n"
    for k in range(1, 6):
        text += f"b{k}: &b{k} [" + ", ".join([f"*{'big' if k == 1 else f'b{k - 1}'}"] * 10) + "]\n"
    return text + "convention: standard\nlinks: *b5\n"


def _many_links(n: int) -> str:
    return "convention: standard\nlinks:\n" + "  - {joint: revolute, a: 0.1}\n" * n


DOS = {
    "billion laughs in com": lambda p: p.write_text(_laughs("name")),
    "billion laughs in name": lambda p: p.write_text(
        _laughs("name").replace("com: *l8", "name: *l8")
    ),
    "links: <alias>": lambda p: p.write_text(_links_alias()),
    "200,000 links": lambda p: p.write_text(_many_links(200_000)),
    "600 links": lambda p: p.write_text(_many_links(600)),
    "100 MB file": lambda p: p.write_text("convention: standard\n# " + "x" * 100_000_000 + "\n"),
    "96 MB description": lambda p: p.write_text(
        "convention: standard\ndescription: "
        + "d" * 96_000_000
        + "\nlinks:\n  - {joint: revolute}\n"
    ),
    "nested 10,000 deep": lambda p: p.write_text(
        "convention: standard\nlinks: " + "[" * 10_000 + "]" * 10_000 + "\n"
    ),
    "1 MB of one-character values": lambda p: p.write_text("links: [" + "0," * 500_000 + "0]\n"),
    "100 MB URDF": lambda p: p.write_text("<robot name='r'>" + " " * 100_000_000 + "</robot>"),
}

MEASURE = textwrap.dedent(
    """
    import json, re, sys, time, warnings
    import armkit, yaml
    warnings.simplefilter("ignore")

    def kib(key):
        return int(re.search(key + r":\\s+(\\d+)", open("/proc/self/status").read()).group(1))

    out = {}
    for path in sys.argv[1:]:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # the peak resident size starts again from the present one
        rss0 = kib("VmRSS")
        t0 = time.process_time()  # CPU seconds: a busy machine does not stretch them
        try:
            robot = armkit.load(path)
            outcome, msg = "loaded", f"{robot.n} links"
        except armkit.ArmkitError as e:
            outcome, msg = type(e).__name__, str(e)
        dt = time.process_time() - t0
        out[path] = {"outcome": outcome, "message": msg, "seconds": dt, "kib": kib("VmHWM") - rss0}
    print(json.dumps(out))
    """
)


def measure(*paths: Path) -> dict[str, dict]:
    """Load each file in one fresh process: outcome, message, seconds (the process's CPU
    time: the work a load costs, whatever else the machine runs) and the growth of the peak
    resident size (KiB) while it loaded."""
    proc = subprocess.run(
        [sys.executable, "-c", MEASURE, *map(str, paths)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


@pytest.fixture(scope="module")
def hostile(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    folder = tmp_path_factory.mktemp("dos")
    paths = {}
    for i, (case, make) in enumerate(DOS.items()):
        paths[case] = folder / (f"{i}.urdf" if "URDF" in case else f"{i}.yaml")
        make(paths[case])
    results = measure(*paths.values())
    for p in paths.values():
        p.unlink()
    return {case: results[str(p)] for case, p in paths.items()}


@pytest.mark.parametrize("case", list(DOS))
def test_hostile_files_fail_fast_in_little_memory_with_a_short_message(case, hostile):
    """Issue 11, item 1: each loads or fails in at most 1 s and 100 MB of memory (the growth
    of the peak resident size of a fresh process while it loads), with a message of at
    most a few hundred characters."""
    r = hostile[case]
    assert r["outcome"] in ("FileFormatError", "loaded"), r
    assert r["seconds"] <= 1.0, r
    assert r["kib"] <= 100 * 1024, r
    assert len(r["message"]) <= 300, r
    if case == "600 links":
        assert "600 links; a robot file holds at most 500" in r["message"]
    if case in ("100 MB file", "96 MB description", "200,000 links"):
        assert "MiB; robot files are at most 1 MiB" in r["message"]


def test_a_file_at_the_limits_loads_in_time(tmp_path):
    """The largest file armkit reads as a robot (500 links, each with its inertia) loads in
    well under a second: the limits refuse only what no robot needs."""
    link = (
        "  - {joint: revolute, a: 0.1, alpha: pi/2, qlim: [-3, 3], mass: 1.0, "
        "com: [0.05, 0, 0], inertia: [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]}\n"
    )
    path = tmp_path / "long.yaml"
    path.write_text("convention: standard\nlinks:\n" + link * 500)
    r = measure(path)[str(path)]
    assert r["outcome"] == "loaded" and r["message"] == "500 links", r
    assert r["seconds"] <= 1.0 and r["kib"] <= 100 * 1024, r


def test_robot_construction_is_linear_in_the_links():
    """The duplicate-name check counts names once (it was quadratic: 200,000 links never
    finished); 20,000 links are built well within a second, and a repeated name is named."""
    import time

    links = [armkit.Link(a=0.1, name=f"l{i}") for i in range(20_000)]
    t0 = time.process_time()  # CPU seconds: a busy machine does not stretch them
    robot = armkit.Robot(tuple(links), "standard")
    assert robot.n == 20_000 and time.process_time() - t0 < 5.0
    with pytest.raises(armkit.ModelError, match=r"repeated: \['l7'\]"):
        armkit.Robot((*links, links[7]), "standard")


def test_messages_quote_at_most_a_few_dozen_characters_of_a_value():
    """Long names, descriptions and values are cut in messages (item 1)."""
    long = "n" * 1_000_000
    for text in (
        f"name: {long}\nconvention: standard\nlinks:\n  - {{joint: revolute}}\n",
        f"convention: standard\nlinks:\n  - {{joint: revolute, name: {long}}}\n",
        f"convention: {long}\nlinks:\n  - {{joint: revolute}}\n",
        f"convention: standard\nlinks:\n  - {{joint: revolute, a: {'9' * 400}}}\n",
    ):
        with pytest.raises(armkit.FileFormatError) as e:
            armkit.loads(text)
        assert len(str(e.value)) <= 300, str(e.value)[:400]
    with pytest.raises(armkit.InputError) as e:
        armkit.fk(armkit.load("puma560"), ["x" * 10_000] * 6)
    assert len(str(e.value)) <= 300
    big = armkit.Link(name=long)
    with pytest.raises(armkit.ModelError) as e:
        armkit.Robot((big, big), "standard")
    assert len(str(e.value)) <= 300


def test_duplicate_keys_are_refused_with_both_lines():
    """Item 3: YAML keeps the last of two equal keys; a robot file with one is refused."""
    text = "convention: standard\nlinks:\n  - {joint: revolute}\nconvention: modified\n"
    with pytest.raises(
        armkit.FileFormatError, match=r"line 4: .*'convention' is given twice \(first on line 1\)"
    ):
        armkit.loads(text)
    with pytest.raises(armkit.FileFormatError, match="'a' is given twice"):
        armkit.loads("convention: standard\nlinks:\n  - {joint: revolute, a: 1, a: 2}\n")
    # a merge key is not a repetition: explicit keys override merged ones, as YAML says
    robot = armkit.loads(
        "convention: standard\nlinks:\n"
        "  - &l {joint: revolute, a: 1}\n  - {<<: *l, a: 2, name: b}\n"
    )
    assert [lk.a for lk in robot.links] == [1.0, 2.0]


def test_yaml_anchors_within_bounds_are_fine():
    robot = armkit.loads(
        "convention: standard\n"
        "links:\n"
        "  - {joint: revolute, a: 1, mass: 1, com: &c [-0.5, 0, 0], inertia: &i [0, 0.08, 0.08]}\n"
        "  - {joint: revolute, a: 1, mass: 1, com: *c, inertia: *i}\n"
    )
    np.testing.assert_array_equal(robot.links[0].com, robot.links[1].com)


def test_directories_devices_and_odd_names_say_what_they_are(tmp_path):
    """Item 7: a directory is not 'no built-in robot or file named ...'."""
    with pytest.raises(armkit.RobotNotFoundError, match="is a directory, not a robot file"):
        armkit.load(tmp_path)
    with pytest.raises(armkit.RobotNotFoundError, match="is not a regular file"):
        armkit.load("/dev/null")
    with pytest.raises(armkit.InputError, match="give a built-in robot's name or a file's path"):
        armkit.load(None)
    with pytest.raises(
        armkit.InputError, match=r"loads: text must be the text of a robot file \(str\); got int"
    ):
        armkit.loads(5)
    with pytest.raises(armkit.InputError, match=r"dumps needs an armkit\.Robot; got NoneType"):
        armkit.dumps(None)
    with pytest.raises(armkit.RobotNotFoundError, match="no built-in robot or file named"):
        armkit.load("a\x00b")
    with pytest.raises(armkit.InputError, match="save: cannot write"):
        armkit.save(armkit.load("planar-2r"), tmp_path / "missing" / "r.yaml")
    (tmp_path / "bad.yaml").write_bytes(b"convention: standard\nname: \xff\n")
    with pytest.raises(armkit.FileFormatError, match=r"not UTF-8 text \(byte \d+ is 0xff\)"):
        armkit.load(tmp_path / "bad.yaml")


def test_arithmetic_in_files_has_real_finite_values():
    """Item 6: complex results of the restricted arithmetic and NaN are refused by name."""
    for expr, words in [
        ("(-8)**(1/3)", "has no real value"),
        ("inf-inf", "is not a number (NaN)"),
        ("1/0", "division by zero"),
        ("10**400", "exponent too large"),
        ("9" * 400, "is too large for a float64"),
        ("caf\u00e9", "not a number or arithmetic expression"),
    ]:
        with pytest.raises(armkit.FileFormatError, match=re.escape(words)):
            armkit.loads(f"convention: standard\nlinks:\n  - {{joint: revolute, a: {expr}}}\n")


def test_bad_outcome_helper_catches_what_it_should():
    """The fuzz suite's own check: a plain exception or a NumPy warning is a failure."""
    with pytest.raises(Bad):
        attempt("x", lambda: 1 / 0)
    with pytest.raises(Bad):
        attempt("x", lambda: np.float64(1e308) * 10)
    with pytest.raises(Bad):
        check_finite("x", np.array([1.0, np.nan]))
