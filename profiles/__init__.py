"""Built-in printer and material profiles (TOML data files)."""
