"""Studies over many runs of the scenes: regression goldens, stability matrix, error against
run time, cost per particle-step, lattice calibration.  Run from the checkout's root as
/usr/bin/python3 -m yade_scripts.studies.NAME key=value ..."""
