"""The frepslice command line: the only code that imports both the slicer and the printer host."""
