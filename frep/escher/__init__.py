"""Models after M. C. Escher, built from FRep operations; registered in :mod:`frep.gallery`."""

from frep.escher.day_and_night import day_and_night, day_and_night_solid
from frep.escher.reptiles import reptile_relief
from frep.escher.rind import rind
from frep.escher.sphere_spirals import sphere_spirals

__all__ = ["day_and_night", "day_and_night_solid", "reptile_relief", "rind", "sphere_spirals"]
