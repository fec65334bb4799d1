"""Everything that touches YADE's ``O``: the bonded block and its engines (block), creep,
water, contact dashpots, the slope's bed, grips and forces (loading), and how YADE is
imported (env)."""
