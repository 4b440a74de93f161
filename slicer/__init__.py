"""slicer: samples FRep models per layer and turns them into toolpaths and G-code.

The pipeline is a chain of plain functions between frozen artifacts:
``Shape -> LayerStack -> ToolpathStack -> GcodeProgram`` (see ``slicer.pipeline``).
Units are millimetres and seconds throughout.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("frepslice")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
