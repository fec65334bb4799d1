"""A sea floor that drops away under the calving front (``bed_drop_x`` > 0).

block.build's single floor box is replaced by two fixed boxes of the same material,
thickness and extent (engines/model/front.step_floor): behind the step, at the block's
bottom face, the floor the block stands on; from ``bed_drop_x`` behind the front (+x)
face onwards, the same floor ``bed_drop_depth`` lower.  The front part of the block
then stands over water, held by its bonds to the grounded part and by buoyancy; the
lower floor catches what falls.  The boxes are ordinary bodies, so they are saved with
the scene and a restart keeps them (nothing to redo then).
"""
from ..model.front import front_face, step_floor


def install(sim):
    """Replace the floor box by the stepped floor.  Returns the new box ids ([] when
    ``bed_drop_x`` is 0 or the run resumes from a checkpoint)."""
    v = sim.vals
    if v.get("bed_drop_x", 0.0) <= 0 or sim.resumed:
        return []
    from yade import utils
    O, pk = sim.O, sim.setup.packing
    fid = sim.h["floor_id"]
    old = O.bodies[fid]
    fm = old.material
    c, ext = old.state.pos, old.shape.extents
    O.bodies.erase(fid)
    z_top = c[2] + ext[2]
    x_step = front_face(pk.pos, pk.a) - v["bed_drop_x"]
    ids = []
    for x0, x1, zt in step_floor(c[0] - ext[0], c[0] + ext[0], x_step, z_top, v["bed_drop_depth"]):
        ids.append(O.bodies.append(utils.box((0.5 * (x0 + x1), c[1], zt - ext[2]), (0.5 * (x1 - x0), ext[1], ext[2]),
                                             fixed=True, material=fm)))
    sim.h["floor_id"] = None
    sim.runner.info["bed_drop"] = {"x_step_m": x_step, "depth_m": v["bed_drop_depth"], "floor_ids": ids}
    return ids
