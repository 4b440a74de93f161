# +inf on half the box: inside for render, outside for slice, before
import frep
from frep import X, Y, Z
from frep.expr import BinOp, Const, Select, binary

ball = 25.0 - (X * X + Y * Y + Z * Z)
model = frep.Shape(Select(binary(BinOp.LT, X, 0.0), Const(float("inf")), ball), frep.Box.of((-8,) * 3, (8,) * 3))
