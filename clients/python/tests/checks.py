"""The invariants docs/api.md promises of every grasp database, checked on each answer the tests get."""

from __future__ import annotations

import math

from graspd_client import Grasp, GraspDatabase, PlanParams, SceneGrasp, SceneObject


def check_object(o: SceneObject, params: PlanParams) -> None:
    """The invariants the README promises of every planned object."""
    assert o.counts.segments == len(o.segments)
    assert o.counts.regions == len(o.regions)
    assert o.counts.valid_listed == len(o.grasps.valid) <= o.counts.valid
    if params.max_valid is None:
        assert o.counts.valid_listed == o.counts.valid
    assert o.counts.rejected_listed == len(o.grasps.rejected)
    assert o.counts.triplets + o.counts.pairs == o.counts.valid + o.counts.rejected
    fingers = params.fingers
    assert (o.counts.triplets if fingers == 2 else o.counts.pairs) == 0
    shared = min(len(o.grasps.valid), params.best)
    assert o.grasps.best[:shared] == o.grasps.valid[:shared]
    assert len(o.grasps.best) == min(params.best, o.counts.valid)
    assert len(o.contour.vertices) == len(o.contour.reflex) == len(o.segments)
    x0, y0, x1, y1 = o.bbox
    assert x0 <= o.centroid[0] <= x1 and y0 <= o.centroid[1] <= y1
    scores = [g.quality.score for g in o.grasps.valid if g.quality is not None]
    assert len(scores) == len(o.grasps.valid)
    assert scores == sorted(scores, reverse=True)
    lengths = {r.id: r.length_px for r in o.regions}
    for grasp in o.grasps.valid:
        assert grasp.force_closure and grasp.reason is None and grasp.focus is not None
        assert len(grasp.contacts) == fingers and len(grasp.regions) == fingers
        for contact in grasp.contacts:
            assert contact.independent_range_px is not None
            lo, hi = contact.independent_range_px
            # Ranges are measured along the region: within [0, length] (1e-9 px of rounding).
            assert -1e-9 <= lo <= contact.beta_px + 1e-9
            assert contact.beta_px - 1e-9 <= hi <= lengths[contact.region] + 1e-9
            assert abs(contact.cone.half_angle_rad - math.atan(params.friction)) < 1e-12
    for grasp in o.grasps.rejected:
        assert not grasp.force_closure and grasp.reason is not None


def as_grasp(g: SceneGrasp) -> Grasp:
    """A scene-level grasp without its object: comparable with the object's own lists."""
    fields = {f: getattr(g, f) for f in Grasp.__dataclass_fields__ if f != "extra"}
    return Grasp(**fields)


def check_database(db: GraspDatabase) -> None:
    """The invariants the README promises of every database: each object's, and the scene's."""
    assert db.api_version == "2"
    assert db.counts.objects_planned == len(db.objects) <= db.counts.objects_found
    ids = [o.id for o in db.objects]
    assert ids == sorted(set(ids))
    for o in db.objects:
        check_object(o, db.params)
    assert db.counts.triplets == sum(o.counts.triplets for o in db.objects)
    assert db.counts.pairs == sum(o.counts.pairs for o in db.objects)
    assert db.counts.valid == sum(o.counts.valid for o in db.objects)
    assert db.counts.rejected == sum(o.counts.rejected for o in db.objects)
    # The scene's best: the top `best` across the objects, each one of its object's own best.
    assert len(db.best) == min(db.params.best, db.counts.valid)
    scores = [g.quality.score for g in db.best if g.quality is not None]
    assert len(scores) == len(db.best) and scores == sorted(scores, reverse=True)
    for g in db.best:
        owner = db.object_by_id(g.object)
        assert owner is not None, f"best grasp names object {g.object}, which was not planned"
        assert as_grasp(g) in owner.grasps.best
    best_of_all = sorted(
        (g.quality.score for o in db.objects for g in o.grasps.best if g.quality is not None), reverse=True
    )
    assert scores == best_of_all[: len(scores)]
