"""Fixtures of the print-server tests: a tiny model, its local slice, no user settings."""

from __future__ import annotations

from pathlib import Path

import pytest

from slicer.cli.main import main

#: A ball of radius 2.5 mm: 25 layers, about 4,000 lines, printed in seconds.
TINY_HF = "my_model(x[3], a[1])\n{\n    my_model = 6.25 - x[1]^2 - x[2]^2 - x[3]^2;\n}\n"
SLICE_ARGS = ["--bbox=-3,-3,-3,3,3,3", "--set", "min_layer_time=0"]


@pytest.fixture(scope="session")
def work(tmp_path_factory) -> Path:
    """A folder with the model, its local slice ``tiny.gcode`` and ``slow.gcode``."""
    folder = tmp_path_factory.mktemp("send")
    (folder / "tiny.hf").write_text(TINY_HF, encoding="ascii")
    assert main(["slice", str(folder / "tiny.hf"), *SLICE_ARGS,
                 "-o", str(folder / "tiny.gcode")]) == 0
    # The same print after half a minute of dwells, for tests that act on a job while it
    # runs: tiny.gcode alone can end before a signal or a command reaches it on a busy
    # machine.
    (folder / "slow.gcode").write_bytes(b"G4 P500\n" * 60 + (folder / "tiny.gcode").read_bytes())
    return folder


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    """No user's own settings file or key is read."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.delenv("FREPSLICE_API_KEY", raising=False)
