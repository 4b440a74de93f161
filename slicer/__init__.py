"""slicer: samples FRep models per layer and turns them into toolpaths and G-code.

The pipeline is a chain of plain functions between frozen artifacts:
``Shape -> LayerStack -> ToolpathStack -> GcodeProgram`` (see ``slicer.pipeline``).
Units are millimetres and seconds throughout.
"""

#: The package version; pyproject.toml reads it from here (reading the installed metadata
#: instead would import importlib.metadata, a fifth of ``frepslice --help``'s time).
__version__ = "0.2.0"
