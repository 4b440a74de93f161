"""Powder-bed and resin outputs: bitmap stacks, Common Layer Interface files, SL1 archives."""

from slicer.raster.run import RasterResult, slice_raster
from slicer.settings.raster import RasterProfile, apply_raster_overrides, load_raster_profile

__all__ = ["RasterProfile", "RasterResult", "apply_raster_overrides", "load_raster_profile",
           "slice_raster"]
