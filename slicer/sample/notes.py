"""What slicing a mesh found: repairs, and the layers that open holes or self-intersections touch."""

from __future__ import annotations

from slicer.sample.layers import LayerStack

__all__ = ["affected_layers", "mesh_notes", "self_intersecting_layers"]


def affected_layers(shape: object, stack: LayerStack) -> list[int]:
    """Indices of the layers whose plane crosses a hole the mesh repair left open."""
    repair = getattr(shape, "repair", None)
    if repair is None or not repair.open_z:
        return []
    dz = stack.placement.offset[2]
    return [layer.index for layer in stack.layers
            if any(lo <= layer.z - layer.height / 2 - dz <= hi for lo, hi in repair.open_z)]


def self_intersecting_layers(shape: object, stack: LayerStack) -> list[int]:
    """Indices of the layers where the mesh's section rings cross (overlapping shells)."""
    slicer = getattr(shape, "slicer", None)
    if slicer is None:
        return []
    dz = stack.placement.offset[2]
    return [layer.index for layer in stack.layers
            if slicer.section(layer.z - layer.height / 2 - dz).crossings]


def _spans(indices: list[int]) -> str:
    spans: list[list[int]] = []
    for i in indices:
        if spans and spans[-1][1] == i - 1:
            spans[-1][1] = i
        else:
            spans.append([i, i])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in spans)


def mesh_notes(shape: object, stack: LayerStack) -> list[str]:
    """Lines for the user about a sliced mesh: its repairs, and the layers that open holes
    or self-intersections touch."""
    repair = getattr(shape, "repair", None)
    if repair is None:
        return []
    notes = repair.notes()
    layers = affected_layers(shape, stack)
    if layers:
        notes.append(f"{repair.name}: layers {_spans(layers)} cross holes left open")
    crossed = self_intersecting_layers(shape, stack)
    if crossed:
        notes.append(f"{repair.name}: self-intersecting (overlapping shells united) on "
                     f"layers {_spans(crossed)}")
    return notes
