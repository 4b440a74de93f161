"""Seeded fuzzing of every input through the command line: hostile files, profiles, options."""
