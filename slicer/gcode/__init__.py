"""Stage 3: toolpaths to G-code text for Marlin, Klipper or RepRapFirmware. The only writer."""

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
