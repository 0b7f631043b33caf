"""The method's equations (2)-(25) in numpy: the curve, its coverage, winding numbers,
the ground's surfaces (the whole trace on them is aerotrace.reference)."""
