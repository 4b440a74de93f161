"""Start-up: the command line imports heavy packages only in the commands that use them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from slicer.cli import options
from slicer.cli.main import main
from slicer.settings import fdm

#: Packages that take a large share of a second to import, each used by a few commands.
HEAVY = ("trimesh", "scipy", "numba", "skimage", "llvmlite", "networkx")


def _loaded_after(code: str) -> set[str]:
    """Top-level packages in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = (code + "\nimport json, sys\n"
             "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=60)
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_importing_the_command_line_imports_no_heavy_package():
    loaded = _loaded_after("import slicer.cli.main")
    assert not loaded & set(HEAVY), loaded & set(HEAVY)


def test_help_needs_neither_numpy_nor_the_modeller_nor_the_printer_host():
    code = ("import contextlib, io\nfrom slicer.cli.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
            "    main(['--help'])")
    loaded = _loaded_after(code)
    assert not loaded & {"numpy", "frep", "printers", "PIL", "shapely", *HEAVY}


def test_slicing_imports_no_mesh_or_distance_packages_nor_the_renderer():
    """The pipeline of a function model reads no mesh (trimesh), builds no distance
    grid (scipy) and draws no thumbnail until a profile asks for one (PIL)."""
    loaded = _loaded_after("import slicer.pipeline, slicer.cli.main")
    # scikit-image's top level is a lazy loader: what it holds loads when first used.
    assert not loaded & {"trimesh", "scipy", "networkx", "PIL", "numba", "llvmlite"}


def test_the_written_out_default_profile_is_the_settings_default():
    assert options.DEFAULT_PROFILE == fdm.DEFAULT_PROFILE


def test_simulate_help_still_ends_with_the_fault_grammar(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = capsys.readouterr().out
    assert "fault SPEC grammar:" in text and "disconnect-at=N" in text
