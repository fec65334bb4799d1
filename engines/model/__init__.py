"""The model's maths over numpy arrays (no YADE import): packings, micro parameters,
stiffness and stable time step, strain fits, bed geometry, prestress, constants and
the lattice calibration file."""
