# frep.sphere(float("inf")) was an OverflowError traceback while slicing
import frep

model = frep.sphere(float("inf"))
