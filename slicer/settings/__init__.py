"""Profiles: one frozen dataclass per concern, read from TOML and validated (base, fdm, raster)."""
