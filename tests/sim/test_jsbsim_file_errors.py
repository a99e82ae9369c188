"""Broken aircraft, systems, engine and IC files: one line naming the file, exit status 2.

The story (issue 12, class 2): ``value="nan"`` or ``"abc"`` on a coefficient, an unknown unit in
an IC file and junk in a systems file escaped as JSBSim tracebacks (exit 1), some ended the
process (JSBSim calls ``exit`` on an unknown unit; a thruster file with a foreign root element
segfaulted it). Now coordland.jsbsim_inputs checks every file the aircraft names before JSBSim
sees it (numbers finite, units known, components known, no stray text, physical ranges of the
glide path), and what JSBSim itself still raises is one line naming the file and line. ``mc`` and
``tune`` check the same in their own process before any child starts and before writing.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from coordland.cli import main
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.sim

AC = "aircraft/ce500tvc/ce500tvc.xml"
IC = "aircraft/ce500tvc/approach_a2_init.xml"
ENGINE = "aircraft/ce500tvc/Engines/JT15D-1.xml"
NOZZLE = "aircraft/ce500tvc/Engines/ce500tvc_nozzle.xml"
AUTOLAND = "systems/autoland.xml"
GS = '<property value="3.0"> ap/glideslope/angle-deg </property>'

#: (name, file, pattern, replacement (None: delete the file), words of the one line)
CASES = [
    ("nan coefficient", AC, r'<property value="5.16">', '<property value="nan">', "'nan'"),
    ("abc coefficient", AC, r'<property value="5.16">', '<property value="abc">', "'abc'"),
    ("inf in a number", AC, r"<wingarea unit=\"M2\"> 24.2 </wingarea>",
     '<wingarea unit="M2"> -inf </wingarea>', "'-inf'"),
    ("unknown aircraft unit", AC, r'<wingarea unit="M2">', '<wingarea unit="m2">', "unit 'm2'"),
    ("words after a number", AC, r"<wingarea unit=\"M2\"> 24.2 </wingarea>",
     '<wingarea unit="M2"> 24.2 square </wingarea>', "'24.2 square'"),
    ("malformed aircraft", AC, r"</fdm_config>", "", "malformed XML"),
    ("ic unknown unit", IC, r'<altitude unit="FT">', '<altitude unit="FURLONG">', "FURLONG"),
    ("ic unit of another quantity", IC, r'<altitude unit="FT">', '<altitude unit="DEG">',
     "'DEG'"),
    ("ic speed in feet", IC, r'<vc unit="KTS">', '<vc unit="FT">', "'FT'"),
    ("systems unknown element", AUTOLAND, re.escape(GS), GS + '<frobnicate name="x"/>',
     "<frobnicate>"),
    ("systems stray text", AUTOLAND, re.escape(GS), GS + " junk &amp; more", "stray text"),
    ("systems unknown component", AUTOLAND, re.escape(GS),
     GS + '<channel name="j"><frob_filter name="ap/j"/></channel>', "<frob_filter>"),
    ("systems malformed", AUTOLAND, r'<property value="3.0">', '<property value="3.0"',
     "malformed XML"),
    ("systems inf value", AUTOLAND, r'<property value="3.0">', '<property value="inf">', "'inf'"),
    ("systems glide slope -3", AUTOLAND, r'<property value="3.0"> ap/glideslope/angle-deg',
     '<property value="-3.0"> ap/glideslope/angle-deg', "outside 1 .. 6"),
    ("systems glide slope 9", AUTOLAND, r'<property value="3.0"> ap/glideslope/angle-deg',
     '<property value="9"> ap/glideslope/angle-deg', "outside 1 .. 6"),
    ("systems gain word", "systems/autothrottle.xml", r"<gain>[^<]*</gain>", "<gain> big </gain>",
     "'big'"),
    ("engine thrust word", ENGINE, r"<milthrust unit=\"LBS\"> 2200.0 </milthrust>",
     '<milthrust unit="LBS"> lots </milthrust>', "'lots'"),
    ("engine unknown unit", ENGINE, r'<milthrust unit="LBS">', '<milthrust unit="POUNDS">',
     "POUNDS"),
    ("thruster foreign root", NOZZLE, r"<direct name=\"ce500tvc vectoring nozzle\">\s*</direct>",
     "<junk/>", "<junk>"),
    ("systems file missing", "systems/lateral_hold.xml", None, None, "lateral_hold"),
    ("jsbsim's own error", AUTOLAND, re.escape(GS),
     GS + '<channel name="j"><fcs_function name="ap/j"><function><frob><value>1</value></frob>'
     "</function></fcs_function></channel>", "autoland.xml line"),
]  # fmt: skip


@pytest.fixture()
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    copy = tmp_path / "root"
    for sub in ("aircraft", "systems", "scripts"):
        shutil.copytree(REPO_ROOT / sub, copy / sub)
    monkeypatch.setenv("COORDLAND_ROOT", str(copy))
    return copy


def break_file(root: Path, rel: str, pattern: str | None, replacement: str | None) -> str:
    path = root / rel
    if pattern is None:
        path.unlink()
        return path.name
    text = path.read_text()
    bad = re.sub(pattern, replacement or "", text, count=1)
    assert bad != text, rel
    path.write_text(bad)
    return path.name


def one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = main(argv)
    captured = capsys.readouterr()
    lines = [ln for ln in captured.err.splitlines() if ln.strip()]
    assert code == 2, captured.err
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


@pytest.mark.parametrize(("rel", "pattern", "replacement", "words"),
                         [c[1:] for c in CASES], ids=[c[0] for c in CASES])  # fmt: skip
def test_run_names_the_broken_file(
    root: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    rel: str,
    pattern: str | None,
    replacement: str | None,
    words: str,
) -> None:
    name = break_file(root, rel, pattern, replacement)
    out = tmp_path / "out"
    line = one_line(capsys, ["run", "--out", str(out), "--duration", "2", "--no-progress"])
    assert words in line and name.removesuffix(".xml") in line, line
    assert not out.exists() or not any(out.iterdir())  # no log, not even a .partial


BATCH = ["nan coefficient", "ic unknown unit", "systems unknown element",
         "thruster foreign root", "jsbsim's own error"]  # fmt: skip


@pytest.mark.parametrize("command", ["mc", "tune"])
@pytest.mark.parametrize("case", BATCH)
def test_batch_commands_check_before_any_child(
    root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, case: str
) -> None:
    _, rel, pattern, replacement, words = next(c for c in CASES if c[0] == case)
    break_file(root, rel, pattern, replacement)
    out = tmp_path / "out"
    argv = {
        "mc": ["mc", "--runs", "3", "--out", str(out)],
        "tune": ["tune", "--controller", "smc", "--pop", "4", "--generations", "1",
                 "--out", str(out), "--quiet"],
    }[command]  # fmt: skip
    assert words in one_line(capsys, argv)
    assert not out.exists()
