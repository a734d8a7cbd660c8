"""Reading URDF safely: hostile and broken files give a FileFormatError that names the
line, never a partial robot, each within a second and 100 MB; a fuzzer finds no other
outcome."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armkit
from armkit import FileFormatError
from armkit.urdf import MAX_JOINTS, MAX_PARTS, read_urdf
from urdf_cases import DATA, HAND, line_of, with_lines

DECL = '<?xml version="1.0"?>\n'
LAUGHS = (
    DECL
    + '<!DOCTYPE lolz [\n<!ENTITY lol "lol">\n'
    + "".join(
        f'<!ENTITY lol{i} "{("&lol" + str(i - 1 or "") + ";") * 10}">\n' for i in range(1, 10)
    )
    + ']>\n<robot name="&lol9;"/>\n'
)

REFUSED = {
    "doctype": (DECL + "<!DOCTYPE robot>\n<robot/>", 2, "a DOCTYPE"),
    "entity": (DECL + '<!DOCTYPE r [\n<!ENTITY a "x">\n]>\n<robot name="&a;"/>', 2, "a DOCTYPE"),
    "external dtd": (
        DECL + '<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/r.dtd">\n<robot/>',
        2,
        "a DOCTYPE",
    ),
    "billion laughs": (LAUGHS, 2, "a DOCTYPE"),
    "undefined entity": ('<robot name="x">\n  <link name="&a;"/>\n</robot>', 2, "undefined entity"),
    "empty": ("", 1, "no element found"),
    "not xml": ("name: puma\nconvention: standard\n", 1, "syntax error"),
    "not urdf": (DECL + "<sdf>\n</sdf>", 2, "the root element is <sdf>; a URDF file's is <robot>"),
    "bad utf-8": (b'<robot name="x">\n<link name="\xff"/></robot>', 2, "not well-formed"),
    "no links": ('<robot name="x">\n</robot>', 1, "the file has no <link>"),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_refused_documents_name_the_line(case):
    text, line, words = REFUSED[case]
    with pytest.raises(FileFormatError) as e:
        read_urdf(text, "x.urdf")
    assert str(e.value).startswith(f"x.urdf, line {line}: "), str(e.value)
    assert words in str(e.value)


def test_what_defusedxml_refuses_armkit_refuses():
    """armkit sets defusedxml's guards on expat itself (docs/urdf.md says why): the same
    documents are refused as by defusedxml's own parser."""
    from defusedxml import DefusedXmlException
    from defusedxml.ElementTree import fromstring

    for case in ("doctype", "entity", "external dtd", "billion laughs"):
        text = REFUSED[case][0]
        with pytest.raises(DefusedXmlException):
            fromstring(text, forbid_dtd=True)
        with pytest.raises(FileFormatError, match="is refused: URDF needs none"):
            read_urdf(text)


def test_an_external_entity_reads_nothing(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-VALUE")
    text = (
        f'{DECL}<!DOCTYPE r [<!ENTITY x SYSTEM "file://{secret}">]>\n'
        '<robot name="&x;"><link name="&x;"/></robot>'
    )
    with pytest.raises(FileFormatError, match="a DOCTYPE") as e:
        read_urdf(text)
    assert "TOP-SECRET" not in str(e.value)
    with pytest.raises(FileFormatError, match="not valid text"):
        read_urdf('<robot name="\ud800"/>')


def _bad(old: str, new: str, at: str | None = None) -> tuple[str, int]:
    """HAND with one change, and the line the message must name (of ``at`` in the result,
    default of ``new``)."""
    text = with_lines(HAND, old, new)
    return text, line_of(text, at or new)


STRUCTURE = {
    "missing parent": (
        *_bad('<parent link="l2"/>', '<parent link="l9"/>', '<joint name="j3"'),
        "joint 'j3': its parent link 'l9' is not a link of this file",
    ),
    "missing child link": (
        *_bad('<child link="l2"/>', "", '<joint name="j2"'),
        "joint 'j2': needs <child link=...>",
    ),
    "two parents": (
        *_bad('<child link="tip"/>', '<child link="l3"/>', '<joint name="to_tip"'),
        "link 'l3' is already the child of joint 'j3'",
    ),
    "cycle": (
        *_bad(
            '<link name="tip"/>',
            '<link name="tip"/>\n<link name="c1"/><link name="c2"/>'
            '\n<joint name="a" type="fixed"><parent link="c1"/><child link="c2"/></joint>'
            '\n<joint name="b" type="fixed"><parent link="c2"/><child link="c1"/></joint>',
            '<joint name="b"',
        ),
        "the joints form a cycle: links c1, c2 are not below the root 'base' (joint 'b')",
    ),
    "two roots": (
        *_bad(
            '<link name="tip"/>', '<link name="tip"/>\n<link name="stray"/>', '<link name="stray"/>'
        ),
        "2 root links, 'base' (line 3), 'stray' (line",
    ),
    "same link twice": (
        *_bad('<link name="tip"/>', '<link name="tip"/>\n<link name="l2"/>', '<link name="l2"/>'),
        "a second link named 'l2' (the first is on line",
    ),
    "unknown joint type": (
        *_bad('type="continuous"', 'type="ball"', '<joint name="j3"'),
        "joint 'j3': type must be one of revolute, continuous",
    ),
    "zero axis": (
        *_bad('<axis xyz="0 0 -1"/>', '<axis xyz="0 0 0"/>'),
        "joint 'j2': the axis must be a nonzero vector",
    ),
    "two numbers": (
        *_bad('<origin xyz="0 0 0.5" rpy="0 0 0"/>', '<origin xyz="0 0.5"/>'),
        "joint 'j1': xyz='0 0.5' must be 3 numbers",
    ),
    "not a number": (
        *_bad('<mass value="1.5"/>', '<mass value="1,5"/>'),
        "mass: value='1,5' is not a number",
    ),
    "nan": (*_bad('<mass value="1.5"/>', '<mass value="nan"/>'), "is not a number"),
    "overflow": (*_bad('<mass value="1.5"/>', '<mass value="1e999"/>'), "not a finite number"),
    "negative mass": (
        *_bad('<mass value="1.5"/>', '<mass value="-1.5"/>'),
        "link 'l2': inertial: mass must be >= 0; got -1.5",
    ),
    "not psd": (
        *_bad('ixx="0.004"', 'ixx="-0.004"', 'ixx="-0.004"'),
        "link 'l2': inertial: inertia must be positive semi-definite",
    ),
    "asymmetric made symmetric, not psd": (
        *_bad(
            'ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.025"',
            'ixx="0.01" ixy="0.05" ixz="0" iyy="0.02" iyz="0" izz="0.025"',
        ),
        "inertia must be positive semi-definite",
    ),
    "missing ixy": (
        *_bad('ixx="0.01" ixy="0" ixz="0"', 'ixx="0.01" ixz="0"'),
        "<inertia> needs the attribute 'ixy'",
    ),
    "limits crossed": (
        *_bad('lower="-1" upper="2"', 'lower="2" upper="-1"'),
        "joint 'j1': limit lower=2.0 must be below upper=-1.0",
    ),
    "negative effort": (*_bad('effort="10"', 'effort="-10"'), "limit effort=-10.0 must be >= 0"),
    "negative damping": (
        *_bad('damping="0.2"', 'damping="-0.2"'),
        "dynamics damping=-0.2 must be >= 0",
    ),
    "two origins": (
        *_bad('<origin xyz="0 0 0.3"/>', '<origin xyz="0 0 0.3"/><origin/>', "<origin/>"),
        "joint 'f1': a second <origin>",
    ),
}


@pytest.mark.parametrize("case", list(STRUCTURE))
def test_broken_robots_name_the_line(case):
    text, line, words = STRUCTURE[case]
    with pytest.raises(FileFormatError) as e:
        read_urdf(text, "hand.urdf", tip="tip")
    assert str(e.value).startswith(f"hand.urdf, line {line}: "), str(e.value)
    assert words in str(e.value), str(e.value)


def test_an_inertia_no_real_body_has_is_a_warning_or_with_strict_an_error():
    """Principal moments 0.01, 0.02, 0.04 break I1 + I2 >= I3: the file loads with a
    PhysicallyImplausibleWarning that names its line and link, or fails when strict."""
    text, line = _bad(
        'ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.025"',
        'ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.04"',
    )
    words = rf"hand.urdf, line {line}: link 'l1': inertial: inertia is not that of a real body"
    with pytest.warns(armkit.PhysicallyImplausibleWarning, match=words):
        robot = read_urdf(text, "hand.urdf", tip="tip").robot
    D = armkit.mass_matrix(robot, np.zeros(robot.n))  # the dynamics use it as given
    assert np.all(np.isfinite(D)) and np.allclose(D, D.T)
    with pytest.raises(FileFormatError, match=words + ".*strict"):
        read_urdf(text, "hand.urdf", tip="tip", strict=True)


def test_a_truncated_file_is_never_a_partial_robot():
    text = (DATA / "panda.urdf").read_bytes()
    assert armkit.loads_urdf(text, tip="panda_hand_tcp").n == 7
    for cut in range(0, len(text) - 10, len(text) // 60):
        with pytest.raises(FileFormatError, match=r"^<string>, line \d+: "):
            read_urdf(text[:cut], tip="panda_hand_tcp")
    with pytest.raises(FileFormatError, match="no element found"):
        read_urdf(text[: text.rindex(b"</robot>")], tip="panda_hand_tcp")


def test_the_file_and_chain_sizes_are_bounded():
    def chain(n: int) -> str:
        links = "".join(
            f'<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
            f'<child link="l{i}"/><axis xyz="0 0 1"/></joint>'
            for i in range(1, n + 1)
        )
        return f'<robot name="long"><link name="l0"/>{links}</robot>'

    assert read_urdf(chain(MAX_JOINTS)).robot.n == MAX_JOINTS
    with pytest.raises(FileFormatError, match=f"{MAX_JOINTS + 1} moving joints; armkit reads"):
        read_urdf(chain(MAX_JOINTS + 1))
    with pytest.raises(FileFormatError, match=f"more than {MAX_PARTS:,} links and joints"):
        read_urdf(chain(MAX_PARTS // 2 + 1))


# The heavy cases run in a child process that times them and caps its own address space
# at 100 MB above what it has after importing armkit: more would be a MemoryError.
CHILD = textwrap.dedent(
    """
    import json, resource, sys, time
    import armkit
    from armkit.urdf import load_urdf
    try:
        load_urdf(sys.argv[1])  # the first read imports the XML modules
    except armkit.ArmkitError:
        pass
    status = open("/proc/self/status").read()
    vm = int(status.split("VmSize:")[1].split()[0]) * 1024
    resource.setrlimit(resource.RLIMIT_AS, (vm + 100 * 2**20, resource.RLIM_INFINITY))
    out = {}
    for path in sys.argv[2:]:
        # the process's CPU seconds: what the file costs, not what the other work on a
        # shared machine makes the wall clock read
        t = time.process_time()
        try:
            load_urdf(path)
            result = "loaded"
        except armkit.FileFormatError as e:
            result = str(e)
        except MemoryError:
            result = "MemoryError"
        out[path] = [time.process_time() - t, result]
    try:  # the cap is in force: 120 MB more cannot be had
        bytearray(120 * 2**20)
        out["cap"] = "none"
    except MemoryError:
        out["cap"] = "holds"
    print(json.dumps(out))
    """
)


def test_big_and_hostile_files_fail_fast_and_small(tmp_path):
    N = 2_500_000
    cases = {
        "100mb.urdf": None,  # written sparse below
        "elements.urdf": '<robot name="x">' + "<a/>" * N + "</robot>",
        "nested.urdf": '<robot name="x">' + "<a>" * (N // 3) + "</a>" * (N // 3) + "</robot>",
        "attribute.urdf": '<robot name="' + "x" * (4 * N) + '"><link name="a"/></robot>',
        "text.urdf": '<robot name="x"><link name="a">' + "&amp;" * (N * 3 // 4) + "</link></robot>",
        "comment.urdf": '<robot name="x"><!--' + "x" * (4 * N) + "--></robot>",
        "vector.urdf": '<robot name="x"><link name="a"/><link name="b"/><joint name="j" '
        'type="revolute"><parent link="a"/><child link="b"/><origin xyz="'
        + "1 " * (2 * N)
        + '"/></joint></robot>',
        "laughs.urdf": LAUGHS,
    }
    paths = []
    for name, text in cases.items():
        p = tmp_path / name
        if text is None:
            with p.open("wb") as f:
                f.truncate(100 * 2**20)
        else:
            p.write_text(text)
        paths.append(str(p))
    del cases, text
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(DATA / "double_pendulum_continuous.urdf"), *paths],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    report = json.loads(proc.stdout)
    assert report.pop("cap") == "holds"
    assert len(report) == len(paths)
    for path, (seconds, result) in report.items():
        assert result != "loaded" and result.startswith(path), (path, result)
        assert seconds <= 1.0, (path, seconds, result)
    said = [result for _, result in report.values()]
    assert "100.0 MiB; URDF files over 10 MiB are not read" in said[0]
    for i in (1, 2):  # elements, nesting
        assert "more than 200,000 XML elements and text pieces" in said[i]
    assert "no moving joint" in said[3] and "no moving joint" in said[4]  # attribute, text
    assert "has no <link>" in said[5]
    assert "must be 3 numbers" in said[6] and "a DOCTYPE" in said[7]


# ------------------------------------------------------------------------------ fuzzing
PIECES = [
    "<",
    ">",
    "/>",
    "</",
    '"',
    "=",
    " ",
    "\n",
    "link",
    "joint",
    "robot",
    "origin",
    "inertial",
    "mass",
    "inertia",
    "axis",
    "limit",
    "mimic",
    'type="fixed"',
    'type="prismatic"',
    'value="',
    "0",
    "1",
    "-",
    ".",
    "e",
    "9",
    "nan",
    "inf",
    "&amp;",
    "&",
    "<!--",
    "-->",
    "<!DOCTYPE r>",
    "<![CDATA[",
    "]]>",
    "\x00",
    "\xff",
    "\u00e9",
    "parent",
    "child",
    'link="l1"',
    'name="',
    "xyz",
    "rpy",
]


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = HAND
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = min(len(text), i + draw(st.integers(0, 40)))
        action = draw(st.sampled_from(["delete", "insert", "replace", "copy", "cut"]))
        new = "".join(draw(st.lists(st.sampled_from(PIECES), max_size=4)))
        if action == "delete":
            text = text[:i] + text[j:]
        elif action == "insert":
            text = text[:i] + new + text[i:]
        elif action == "replace":
            text = text[:i] + new + text[j:]
        elif action == "copy":
            k = draw(st.integers(0, len(text)))
            text = text[:k] + text[i:j] + text[k:]
        else:
            text = text[:i]
    return text


@settings(max_examples=400)
@given(mutated(), st.sampled_from([None, "tip", "finger", "l2"]), st.booleans())
def test_fuzz_mutated_urdf_is_a_robot_or_an_armkit_error(text, tip, as_bytes):
    data = text.encode("utf-8", "surrogatepass") if as_bytes else text
    try:
        with warnings.catch_warnings():  # a mutated inertia may be implausible: said, not an error
            warnings.simplefilter("ignore", armkit.PhysicallyImplausibleWarning)
            chain = read_urdf(data, "fuzz.urdf", tip=tip)
    except armkit.ArmkitError as e:
        assert str(e).startswith("fuzz.urdf"), str(e)
        return
    r = chain.robot
    assert isinstance(r, armkit.Robot) and 1 <= r.n <= 4
    assert chain.tip in (tip or chain.tip,) and r.link_names[-1] in text
