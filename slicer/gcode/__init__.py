"""Stage 3, G-code: toolpaths to text (the only writer), travel, arcs, time estimate, reader."""

from slicer.gcode.program import (
    VERSION,
    GcodeProgram,
    GcodeStats,
    emit_gcode,
    format_duration,
    start_block,
    stream_gcode,
)
from slicer.gcode.segments import extrusion_per_mm

__all__ = ["VERSION", "GcodeProgram", "GcodeStats", "emit_gcode", "extrusion_per_mm",
           "format_duration", "start_block", "stream_gcode"]
