"""G-code the host writes itself: pause, resume, cancel, and resuming a job from a line."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from printers.gcode import MachineState, SourceLine, source_lines
from printers.host.settings import StreamSettings
from printers.protocol import Position

__all__ = ["cancel_script", "find_layer_line", "park_script", "resume_job", "unpark_script"]


def _f(value: float) -> str:
    return f"{value:.3f}".rstrip("0").rstrip(".") or "0"


def park_script(settings: StreamSettings) -> list[str]:
    """Return the commands that move the head away from the print after a pause."""
    lines = ["M83", f"G1 E-{_f(settings.park_retract)} F2400", "G91",
             f"G1 Z{_f(settings.park_lift)} F600", "G90"]  # fmt: skip
    if settings.park_x is not None and settings.park_y is not None:
        lines.append(f"G1 X{_f(settings.park_x)} Y{_f(settings.park_y)} F6000")
    return lines


def restore_modes(state: MachineState, e: float | None) -> list[str]:
    """Return the commands that restore the job's modes, E position and feed rate."""
    lines = ["M83"] if state.relative_e else ["M82"]
    if e is not None and not state.relative_e:
        lines.append(f"G92 E{_f(e)}")
    lines.append("G90" if state.absolute_xyz else "G91")
    lines.append(f"G1 F{_f(state.feedrate)}")
    return lines


def unpark_script(settings: StreamSettings, at: Position, state: MachineState) -> list[str]:
    """Return the commands that undo :func:`park_script` and restore the job's modes.

    Parameters
    ----------
    at : Position
        The firmware's position when the pause began (its M114 reply after M400).
    state : MachineState
        Modes and feed rate of the job at the pause.
    """
    lines = ["G90", f"G1 X{_f(at.x)} Y{_f(at.y)} F6000", f"G1 Z{_f(at.z)} F600",
             "M83", f"G1 E{_f(settings.park_retract)} F2400"]  # fmt: skip
    return lines + restore_modes(state, at.e)


def cancel_script() -> list[str]:
    """Return the commands that leave the printer safe: heaters, fan and motors off."""
    return ["M104 S0", "M140 S0", "M107", "M84"]


def _resume_preamble(state: MachineState, home_xy: bool) -> list[str]:
    lines = []
    if state.bed > 0:
        lines.append(f"M140 S{_f(state.bed)}")
    if state.hotend > 0:
        lines.append(f"M104 S{_f(state.hotend)}")
    if state.bed > 0:
        lines.append(f"M190 S{_f(state.bed)}")
    if state.hotend > 0:
        lines.append(f"M109 S{_f(state.hotend)}")
    if home_xy:
        lines.append("G28 X Y")
    # Z is not homed: the nozzle would hit the part. The board is assumed to have kept its
    # height (steppers hold Z on most printers), so the last Z is declared as current.
    lines += ["G90", f"G92 Z{_f(state.z)}", f"G1 Z{_f(state.z + 1.0)} F600",
              f"G1 X{_f(state.x)} Y{_f(state.y)} F6000", f"G1 Z{_f(state.z)} F600"]  # fmt: skip
    if state.fan > 0:
        lines.append(f"M106 S{_f(state.fan)}")
    return lines + restore_modes(state, state.e)


def find_layer_line(lines: Iterable[str], layer: int) -> int:
    """Return the input line of the ``;LAYER:<layer>`` comment.

    Raises
    ------
    ValueError
        If the layer does not occur.
    """
    for source in source_lines(lines):
        if source.layer == layer:
            return source.number if source.number is not None else 1
    raise ValueError(f"layer {layer} not found (no ';LAYER:{layer}' comment)")


def resume_job(
    lines: Iterable[str], from_line: int, *, home_xy: bool = True
) -> Iterator[SourceLine]:
    """Yield the commands that resume a job at input line ``from_line`` on a rebooted board.

    The lines before ``from_line`` are read, not sent, to learn the temperatures, modes,
    position, E and fan they set; a preamble restores those (heating first, then XY
    homing, then the position) and the job goes on from ``from_line``.

    Parameters
    ----------
    lines : Iterable[str]
        The whole job, from its first line.
    from_line : int
        1-based input line to start sending at.
    home_xy : bool
        Home X and Y before moving back (a rebooted board does not know where it is).
    """
    state = MachineState()
    iterator = source_lines(lines)
    first: SourceLine | None = None
    for source in iterator:
        if source.number is not None and source.number >= from_line:
            first = source
            break
        state = state.advance(source.command)
    if first is None:
        return
    for command in _resume_preamble(state, home_xy):
        yield SourceLine(command, None, first.layer)
    yield first
    yield from iterator
