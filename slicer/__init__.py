"""slicer: samples FRep models per layer and turns them into toolpaths and G-code.

The pipeline is a chain of plain functions between frozen artifacts:
``Shape -> LayerStack -> ToolpathStack -> GcodeProgram`` (see ``slicer.pipeline``).
Units are millimetres and seconds throughout.
"""
