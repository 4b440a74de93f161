# a field that is NaN on half the box (sqrt of a negative number)
import frep
from frep import X, Y, Z
from frep.expr import UnOp, unary

ball = 25.0 - (X * X + Y * Y + Z * Z)
model = frep.Shape(ball + unary(UnOp.SQRT, X) - unary(UnOp.SQRT, X), frep.Box.of((-8,) * 3, (8,) * 3))
