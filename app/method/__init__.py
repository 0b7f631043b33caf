"""The method's equations (2)-(25) in numpy: the curve, its coverage, winding numbers,
the ground's surfaces, and the whole trace as a float64 reference."""
