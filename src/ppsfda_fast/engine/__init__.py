"""The engine: lines -> precondition -> octic coefficients -> roots -> verified zeros
-> modes, the exact path for rows floating point cannot decide, and the choice of
engine (NumPy or the compiled C solver)."""
