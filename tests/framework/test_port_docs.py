"""Ports declared in a node class's docstring (``Ports:``): what each entry becomes, and bad entries."""

from __future__ import annotations

import subprocess
import sys

import pytest

from capermoma_bt.framework.catalog import ScriptCode
from capermoma_bt.framework.nodetype import Decorator
from capermoma_bt.framework.ports import InOutPort, InputPort, OutputPort
from capermoma_bt.framework.skill import Skill
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib.ports import FACE_TARGET, FAILURES, TARGET_POINT


class Drive(Skill):
    """Drive somewhere.

    More prose, which is no port.

    Ports:
        target_point (in shared, optional): default: the tracker's estimate
        speed (in float = 0.5): how fast, as a fraction of the limits; a long description that goes on
            over a second line
        mode (in str = "reachability"): how
        count (in int, required): must be set though it is read
        tilts (in list[float] = "-0.55,-0.95"): head tilts
        face_target (in shared = True): false: face the way
        failures (inout shared, required): appended to
        pose (out Pose2D): where it stopped
        log (inout object):
    """

    shared_ports = (TARGET_POINT, FACE_TARGET, FAILURES)


def test_entries_become_the_ports_code_would_declare() -> None:
    assert Drive.ports == (
        TARGET_POINT.input("default: the tracker's estimate", required=False),
        InputPort(
            "speed",
            float,
            default=0.5,
            description="how fast, as a fraction of the limits; a long description that goes on over a second line",
        ),
        InputPort("mode", str, default="reachability", description="how"),
        InputPort("count", int, required=True, description="must be set though it is read"),
        InputPort("tilts", list[float], default="-0.55,-0.95", description="head tilts"),
        FACE_TARGET.input("false: face the way", default=True),
        FAILURES.inout("appended to", required=True),
        OutputPort("pose", Pose2D, description="where it stopped"),
        InOutPort("log", object),
    )
    spec = Drive.spec()
    assert spec.description == "Drive somewhere."
    assert list(spec.ports)[-1] == "budget_s"
    assert not spec.ports["target_point"].required and spec.ports["count"].required


def test_framework_types_need_no_import_and_no_section_means_no_ports() -> None:
    class Gate(Decorator):
        """Tick the child when a script holds.

        Ports:
            if (in ScriptCode): the script
        """

    class Plain(Skill):
        """No ports here."""

    assert Gate.ports == (InputPort("if", ScriptCode, required=True, description="the script"),)
    assert Plain.ports == ()


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("speed (float = 0.5): no direction", "is not of the form"),
        ("speed (in Speedy = 0.5): unknown type", "unknown type 'Speedy'"),
        ("speed (in float = fast): not a literal", "is not a Python literal"),
        ("grasps (in shared): not listed", "not among the class's shared_ports"),
    ],
)
def test_bad_entries_are_refused_with_the_class_named(entry: str, message: str) -> None:
    with pytest.raises(TypeError, match=message) as err:
        type("Bad", (Skill,), {"__doc__": f"Bad.\n\n    Ports:\n        {entry}\n    ", "__module__": __name__})
    assert "Bad" in str(err.value)


def test_ports_declared_twice_are_refused() -> None:
    with pytest.raises(TypeError, match="declares ports twice"):

        class Twice(Skill):
            """Twice.

            Ports:
                a (in int = 1): one
            """

            ports = (InputPort("a", int, default=1),)


def test_python_OO_is_refused_with_one_line() -> None:
    """Under -OO the docstrings (and so the ports) are gone: the CLI says so and exits 2."""
    code = "import sys; from capermoma_bt.cli import main; sys.exit(main(['plugins', 'list']))"
    done = subprocess.run([sys.executable, "-OO", "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 2
    assert "-OO" in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
