"""Every command and snippet in the README runs as written, so the README cannot drift.

Commands run in one folder in the README's order (later ones read what earlier ones wrote).
Usage lines with placeholders (``MODEL``, ``[-p PROFILE]``) are skipped; the install half
of the quick start is what CI itself runs. To keep the suite quick, a few heavy models are
swapped for light ones (``SMALLER``), the prints go to the simulated printer at full speed,
and a print of a gallery model prints a small one: those are the only changes made.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")

#: Heavy models swapped for light ones: same command, smaller work.
SMALLER = {"gallery:rind": "gallery:sphere", "gallery:torus": "gallery:sphere"}
#: What stands for a printer port in the README.
PORTS = ("/dev/ttyUSB0", "/dev/pts/7")
#: A small part for the print examples (a print of the torus takes minutes at 115200 baud).
SMALL_PART = "import frep\nmodel = frep.box((6, 6, 0.6))\n"
HF_MODEL = """my_model(x[3], a[1])
{
  array c[3];
  c = [0, 0, 0];
  my_model = hfSphere(x, c, 8);
}
"""

VM_DISC = "# a disc of radius 1\nx var-x\ny var-y\nx2 square x\ny2 square y\n" \
          "r2 add x2 y2\nr sqrt r2\none const 1\nd sub r one\n"


def blocks(kind: str) -> list[str]:
    """The README's fenced code blocks of one kind (``sh``, ``python``), in order."""
    return [m.group(1) for m in re.finditer(rf"```{kind}\n(.*?)```", README, re.S)]


def commands() -> list[str]:
    """Every runnable ``frepslice`` line of the README's shell blocks, in order."""
    out = []
    for block in blocks("sh"):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            if "&& .venv/bin/frepslice " in line:  # the quick start: its slicing half
                line = "frepslice " + line.split("&& .venv/bin/frepslice ", 1)[1]
            if not line.startswith("frepslice ") or re.search(r"\b[A-Z]{4,}\b|\[", line):
                continue
            out.append(line)
    return out


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """A folder holding the README's model files, and a simulated printer on a pty."""
    folder = tmp_path_factory.mktemp("readme")
    for block in blocks("python"):
        first = block.splitlines()[0]
        if first.startswith("# ") and first.endswith(".py"):
            (folder / first[2:]).write_text(block, encoding="utf-8")
    (folder / "model.hf").write_text(HF_MODEL, encoding="ascii")
    (folder / "disc.vm").write_text(VM_DISC, encoding="ascii")
    (folder / "small.py").write_text(SMALL_PART, encoding="ascii")
    sim = subprocess.Popen([sys.executable, "-m", "slicer", "simulate", "--baud", "1000000",
                            "--time-scale", "1000"], cwd=folder, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    port = sim.stdout.readline().strip()
    assert port.startswith("/dev/"), sim.stderr.read()
    yield folder, port
    sim.terminate()
    sim.wait(timeout=10)


def test_the_readme_has_commands_to_run():
    found = commands()
    assert len(found) >= 15
    assert found[0] == "frepslice slice gallery:sphere -o sphere.gcode"


@pytest.mark.parametrize("line", commands())
def test_readme_command_runs(line, workspace):
    folder, port = workspace
    for heavy, light in SMALLER.items():
        line = line.replace(heavy, light)
    args = shlex.split(line)[1:]
    if args[0] == "print":
        if "part.gcode" in args and not (folder / "part.gcode").exists():
            _run(["slice", "small.py", "-o", "part.gcode"], folder)
        args = ["small.py" if a.startswith("gallery:") else a for a in args]
        args = [port if a in PORTS else a for a in args]
        args = [a if a != "115200" else "1000000" for a in args]
    if args[0] == "simulate":
        _simulate_starts(args, folder)
        return
    result = _run(args, folder)
    assert result.returncode == 0, f"{line}\n{result.stderr}"
    assert "Traceback" not in result.stderr


def _run(args: list[str], folder: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "slicer", *args], cwd=folder,
                          capture_output=True, text=True, timeout=300)


def _simulate_starts(args: list[str], folder: Path) -> None:
    """A simulator runs until stopped: it must come up and name its port."""
    link = folder / "ttySIM"
    args = [str(link) if a == "/tmp/ttySIM" else a for a in args]
    sim = subprocess.Popen([sys.executable, "-m", "slicer", *args], cwd=folder,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = sim.stdout.readline().strip()
        assert port.startswith("/dev/") or port == str(link), sim.stderr.read()
    finally:
        sim.terminate()
        sim.wait(timeout=10)


def test_readme_python_snippets_define_models(workspace, tmp_path):
    import trimesh

    from frep.shape import Shape

    folder, _ = workspace
    trimesh.creation.box((20, 20, 20)).export(tmp_path / "scan.stl")
    for block in blocks("python"):
        namespace: dict = {}
        cwd = Path.cwd()
        try:
            import os

            os.chdir(tmp_path)
            exec(compile(block, "README.md", "exec"), namespace)  # the README's own code
        finally:
            os.chdir(cwd)
        assert isinstance(namespace.get("model"), Shape), block.splitlines()[0]
        inside = namespace["model"].evaluate([[0.0, 0.0, 0.0], [1e3, 1e3, 1e3]])
        assert inside.shape == (2,) and inside[1] < 0
