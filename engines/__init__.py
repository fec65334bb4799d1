"""The particle model of glacier ice, in three layers that import one way:

* ``engines.run``   -- run machinery: parameters and their parser, consistency checks,
  the pre-YADE setup, the scene glue, the run loop (outputs, guard, restart), batch;
* ``engines.yade``  -- everything that touches YADE's ``O``: the bonded block, creep,
  water, dashpots, the slope's bed, boundary conditions;
* ``engines.model`` -- the model's maths over numpy arrays; never imports YADE.

Scenes (yade_scripts/) import engines.run and engines.yade; run imports yade and model;
yade imports model; model imports only itself.
"""
