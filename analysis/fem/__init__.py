"""Full-Stokes continuum reference for the Fig. 4 spreading block (legacy DOLFIN).

Modules: the parameters with their checks and derived scales (params), outline
and mesh geometry in plain numpy (geometry), the Glen-law Stokes solver and the
free-surface time loop (solver, the only one that imports DOLFIN, on first
use), and the result records with their files (results).  The command line is
analysis/stokes_spreading.py; analysis/stokes_refinement.py is the convergence
study.  Nothing here imports YADE.
"""
