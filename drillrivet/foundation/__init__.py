"""Foundation: errors, units, rotations, validation, float subproblems (imports nothing above it)."""
