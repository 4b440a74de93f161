"""Stage 3, G-code: toolpaths to text (the only writer), travel, arcs, time estimate, reader."""

from slicer.gcode.moves import extrusion_per_mm
from slicer.gcode.program import (
    VERSION,
    GcodeProgram,
    GcodeStats,
    emit_gcode,
    format_duration,
    start_block,
    stream_gcode,
)

__all__ = ["VERSION", "GcodeProgram", "GcodeStats", "emit_gcode", "extrusion_per_mm",
           "format_duration", "start_block", "stream_gcode"]
