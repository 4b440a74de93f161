"""Stage 2, planning: layer regions into toolpaths (walls, skins, infill, support) per layer."""
