"""Typed results of the graspd service, one frozen dataclass per schema of ``openapi/openapi.json``.

Each class has an explicit ``from_dict`` that checks the types of the fields the schema requires and
fills the optional ones with ``None``. Fields the schema does not (yet) name are kept, untouched, in
``extra`` (forward compatible: a newer server may add fields without breaking this client).
A body that does not fit its schema raises :class:`ResponseShapeError` naming the offending path.

Coordinates follow the service: image pixels, x right, y down, origin at the top-left corner of the
top-left pixel; 3-D values are in the rectified left camera's optical frame, metres.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
#: A decoded JSON value (the name stays usable inside classes with a field called `object`).
Json = object


class ResponseShapeError(ValueError):
    """A response body does not have the shape its OpenAPI schema promises."""

    def __init__(self, path: str, expected: str, got: object) -> None:
        shown = repr(got)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{path}: expected {expected}, got {shown}")
        self.path = path


# --- field readers: each takes the parent object, the key and the path used in error messages ---


def _obj(value: object, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ResponseShapeError(path, "an object", value)
    return value


def _req(d: Mapping[str, Any], key: str, path: str) -> Any:
    if key not in d:
        raise ResponseShapeError(f"{path}.{key}", "a value (required field missing)", None)
    return d[key]


def _as_float(value: object, path: str) -> float:
    # bool is an int in Python, never a number in JSON.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ResponseShapeError(path, "a number", value)
    return float(value)


def _as_int(value: object, path: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ResponseShapeError(path, "an integer", value)
    return value


def _as_str(value: object, path: str) -> str:
    if not isinstance(value, str):
        raise ResponseShapeError(path, "a string", value)
    return value


def _as_bool(value: object, path: str) -> bool:
    if not isinstance(value, bool):
        raise ResponseShapeError(path, "a boolean", value)
    return value


def _as_list(value: object, path: str) -> Sequence[Any]:
    if not isinstance(value, list):
        raise ResponseShapeError(path, "an array", value)
    return value


def _floats(value: object, path: str, n: int | None = None) -> tuple[float, ...]:
    items = _as_list(value, path)
    if n is not None and len(items) != n:
        raise ResponseShapeError(path, f"an array of {n} numbers", value)
    return tuple(_as_float(x, f"{path}[{i}]") for i, x in enumerate(items))


def _ints(value: object, path: str, n: int | None = None) -> tuple[int, ...]:
    items = _as_list(value, path)
    if n is not None and len(items) != n:
        raise ResponseShapeError(path, f"an array of {n} integers", value)
    return tuple(_as_int(x, f"{path}[{i}]") for i, x in enumerate(items))


def _vec2(value: object, path: str) -> Vec2:
    x, y = _floats(value, path, 2)
    return (x, y)


def _vec3(value: object, path: str) -> Vec3:
    x, y, z = _floats(value, path, 3)
    return (x, y, z)


def _f(d: Mapping[str, Any], key: str, path: str) -> float:
    return _as_float(_req(d, key, path), f"{path}.{key}")


def _i(d: Mapping[str, Any], key: str, path: str) -> int:
    return _as_int(_req(d, key, path), f"{path}.{key}")


def _s(d: Mapping[str, Any], key: str, path: str) -> str:
    return _as_str(_req(d, key, path), f"{path}.{key}")


def _b(d: Mapping[str, Any], key: str, path: str) -> bool:
    return _as_bool(_req(d, key, path), f"{path}.{key}")


def _opt_f(d: Mapping[str, Any], key: str, path: str) -> float | None:
    value = d.get(key)
    return None if value is None else _as_float(value, f"{path}.{key}")


def _opt_i(d: Mapping[str, Any], key: str, path: str) -> int | None:
    value = d.get(key)
    return None if value is None else _as_int(value, f"{path}.{key}")


def _opt_s(d: Mapping[str, Any], key: str, path: str) -> str | None:
    value = d.get(key)
    return None if value is None else _as_str(value, f"{path}.{key}")


def _opt_vec2(d: Mapping[str, Any], key: str, path: str) -> Vec2 | None:
    value = d.get(key)
    return None if value is None else _vec2(value, f"{path}.{key}")


def _opt_vec3(d: Mapping[str, Any], key: str, path: str) -> Vec3 | None:
    value = d.get(key)
    return None if value is None else _vec3(value, f"{path}.{key}")


def _extra(d: Mapping[str, Any], cls: type[Any]) -> Mapping[str, Any]:
    known = {f for f in cls.__dataclass_fields__ if f != "extra"}
    return {k: v for k, v in d.items() if k not in known}


def _extra_field() -> Any:
    # Unknown fields ride along but take no part in equality, hashing or repr.
    return field(default_factory=dict, compare=False, hash=False, repr=False)


# --- operations ---


@dataclass(frozen=True, kw_only=True)
class Health:
    """``/healthz`` and ``/readyz``: ``status`` is ``ok`` (liveness) or ``ready`` (readiness)."""

    status: str
    version: str
    plans_running: int
    plans_queued: int
    plan_slots: int
    #: From the response's ``X-Request-Id`` header (not part of the body).
    request_id: str | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, request_id: str | None = None, path: str = "health") -> Health:
        d = _obj(value, path)
        return cls(
            status=_s(d, "status", path),
            version=_s(d, "version", path),
            plans_running=_i(d, "plans_running", path),
            plans_queued=_i(d, "plans_queued", path),
            plan_slots=_i(d, "plan_slots", path),
            request_id=request_id,
            extra=_extra(d, cls),
        )


# --- /v1/analyze ---


@dataclass(frozen=True, kw_only=True)
class Contact:
    """A contact given to :meth:`graspd_client.Client.analyze`: a point and the object's inward
    normal there (need not be unit)."""

    point: Vec2
    inward_normal: Vec2

    def to_dict(self) -> dict[str, list[float]]:
        return {"point": list(self.point), "inward_normal": list(self.inward_normal)}


@dataclass(frozen=True, kw_only=True)
class AnalyzeResult:
    """The verdict of ``/v1/analyze`` (schema ``Analysis``)."""

    force_closure: bool
    #: Ferrari-Canny epsilon (L1) with torque scale rho; 0 when not force-closure.
    epsilon_l1: float
    #: For three contacts that close: where their lines of action meet.
    focus: Vec2 | None = None
    #: The smallest mu at which these contacts close; None if not even at mu = 1000.
    min_friction: float | None = None
    #: Why the contacts do not close (a ``Rejection`` value); None when they do.
    reason: str | None = None
    #: From the response's ``X-Request-Id`` header (not part of the body).
    request_id: str | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, request_id: str | None = None, path: str = "analysis") -> AnalyzeResult:
        d = _obj(value, path)
        return cls(
            force_closure=_b(d, "force_closure", path),
            epsilon_l1=_f(d, "epsilon_l1", path),
            focus=_opt_vec2(d, "focus", path),
            min_friction=_opt_f(d, "min_friction", path),
            reason=_opt_s(d, "reason", path),
            request_id=request_id,
            extra=_extra(d, cls),
        )


# --- the grasp database ---


@dataclass(frozen=True, kw_only=True)
class ImageInfo:
    width: int
    height: int
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "image") -> ImageInfo:
        d = _obj(value, path)
        return cls(width=_i(d, "width", path), height=_i(d, "height", path), extra=_extra(d, cls))


@dataclass(frozen=True, kw_only=True)
class PlanParams:
    """The effective planning parameters, defaults filled in (schema ``PlanParams``)."""

    finger_radius_px: float
    blur_sigma: float
    segmentation: str
    polarity: str
    fit_tolerance_px: float
    merge_angle_deg: float
    #: Smallest object, px^2; ``None``: the server's default, 0.1 % of the image (or roi; 0.2 % on
    #: the RGB-D and stereo routes), at least 64.
    min_area_px: float | None
    #: ``all`` (every object found) or ``largest``.
    objects: str
    #: Most objects planned (beyond it the largest are kept, with a warning).
    max_objects: int
    #: ``drop`` (segmented objects touching the image's or roi's edge are background) or ``keep``.
    border_objects: str
    #: ``on`` (segmented regions of touching compact parts are cut apart) or ``off``.
    split_touching: str
    friction: float
    best: int
    max_rejected: int
    rank_by: str
    max_triplets: int
    #: ``(x0, y0, x1, y1)``: the pixels x0 <= x < x1, y0 <= y < y1.
    roi: tuple[int, int, int, int] | None = None
    #: ``(x, y)``: only the object under this pixel was planned.
    at: tuple[int, int] | None = None
    max_hand_span_px: float | None = None
    #: 3 (point fingers, triplets of regions) or 2 (a parallel jaw, pairs of regions).
    fingers: int = 3
    #: A parallel jaw's stroke, px; ``None``: no limit.
    max_opening_px: float | None = None
    #: How far a jaw's pad reaches past its contact across the closing line, px; ``None``: the
    #: fingertip's radius.
    jaw_depth_px: float | None = None
    cone_length_px: float | None = None
    #: How many valid grasps are listed; ``None``: all of them.
    max_valid: int | None = None
    #: Side of the surface model's window, px; ``None``: half the image's shorter side.
    surface_scale_px: float | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "params") -> PlanParams:
        d = _obj(value, path)
        roi_value = d.get("roi")
        roi: tuple[int, int, int, int] | None = None
        if roi_value is not None:
            x0, y0, x1, y1 = _ints(roi_value, f"{path}.roi", 4)
            roi = (x0, y0, x1, y1)
        at_value = d.get("at")
        at: tuple[int, int] | None = None
        if at_value is not None:
            ax, ay = _ints(at_value, f"{path}.at", 2)
            at = (ax, ay)
        return cls(
            finger_radius_px=_f(d, "finger_radius_px", path),
            blur_sigma=_f(d, "blur_sigma", path),
            segmentation=_s(d, "segmentation", path),
            polarity=_s(d, "polarity", path),
            fit_tolerance_px=_f(d, "fit_tolerance_px", path),
            merge_angle_deg=_f(d, "merge_angle_deg", path),
            min_area_px=_opt_f(d, "min_area_px", path),
            objects=_s(d, "objects", path),
            max_objects=_i(d, "max_objects", path),
            border_objects=_s(d, "border_objects", path),
            split_touching=_s(d, "split_touching", path),
            friction=_f(d, "friction", path),
            best=_i(d, "best", path),
            max_rejected=_i(d, "max_rejected", path),
            rank_by=_s(d, "rank_by", path),
            max_triplets=_i(d, "max_triplets", path),
            roi=roi,
            at=at,
            max_hand_span_px=_opt_f(d, "max_hand_span_px", path),
            fingers=_opt_i(d, "fingers", path) or 3,
            max_opening_px=_opt_f(d, "max_opening_px", path),
            jaw_depth_px=_opt_f(d, "jaw_depth_px", path),
            cone_length_px=_opt_f(d, "cone_length_px", path),
            max_valid=_opt_i(d, "max_valid", path),
            surface_scale_px=_opt_f(d, "surface_scale_px", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class ContourInfo:
    """The polygon's vertices, counter-clockwise as displayed, and which of them are reflex."""

    vertices: tuple[Vec2, ...]
    reflex: tuple[bool, ...]
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "contour") -> ContourInfo:
        d = _obj(value, path)
        vp = f"{path}.vertices"
        rp = f"{path}.reflex"
        return cls(
            vertices=tuple(
                _vec2(v, f"{vp}[{i}]") for i, v in enumerate(_as_list(_req(d, "vertices", path), vp))
            ),
            reflex=tuple(
                _as_bool(r, f"{rp}[{i}]") for i, r in enumerate(_as_list(_req(d, "reflex", path), rp))
            ),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Segment:
    """One polygon side: segment ``id`` runs from vertex ``id`` to vertex ``id + 1``."""

    id: int
    start: Vec2
    end: Vec2
    length_px: float
    #: Unit normal pointing into the object.
    inward_normal: Vec2
    fit_rms_px: float
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "segment") -> Segment:
        d = _obj(value, path)
        return cls(
            id=_i(d, "id", path),
            start=_vec2(_req(d, "start", path), f"{path}.start"),
            end=_vec2(_req(d, "end", path), f"{path}.end"),
            length_px=_f(d, "length_px", path),
            inward_normal=_vec2(_req(d, "inward_normal", path), f"{path}.inward_normal"),
            fit_rms_px=_f(d, "fit_rms_px", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Region:
    """A grasping region on one segment: a contact on it is ``start + beta (end - start) / length_px``
    for 0 <= beta <= ``length_px``."""

    id: int
    segment: int
    start: Vec2
    end: Vec2
    length_px: float
    inward_normal: Vec2
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "region") -> Region:
        d = _obj(value, path)
        return cls(
            id=_i(d, "id", path),
            segment=_i(d, "segment", path),
            start=_vec2(_req(d, "start", path), f"{path}.start"),
            end=_vec2(_req(d, "end", path), f"{path}.end"),
            length_px=_f(d, "length_px", path),
            inward_normal=_vec2(_req(d, "inward_normal", path), f"{path}.inward_normal"),
            extra=_extra(d, cls),
        )

    def point_at(self, beta_px: float) -> Vec2:
        """The contact ``beta_px`` along the region from its start."""
        if self.length_px <= 0.0:
            return self.start
        s = beta_px / self.length_px
        return (
            self.start[0] + s * (self.end[0] - self.start[0]),
            self.start[1] + s * (self.end[1] - self.start[1]),
        )


@dataclass(frozen=True, kw_only=True)
class ExcludedSegment:
    segment: int
    #: ``too_short``, ``unreachable`` or ``picture_edge``.
    reason: str
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "excluded_segment") -> ExcludedSegment:
        d = _obj(value, path)
        return cls(segment=_i(d, "segment", path), reason=_s(d, "reason", path), extra=_extra(d, cls))


@dataclass(frozen=True, kw_only=True)
class FrictionCone:
    """The friction cone as the paper's triangle: the apex and a point on each edge; left and right
    as seen from the apex looking into the object on screen."""

    apex: Vec2
    left: Vec2
    right: Vec2
    #: atan(mu), radians.
    half_angle_rad: float
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "cone") -> FrictionCone:
        d = _obj(value, path)
        return cls(
            apex=_vec2(_req(d, "apex", path), f"{path}.apex"),
            left=_vec2(_req(d, "left", path), f"{path}.left"),
            right=_vec2(_req(d, "right", path), f"{path}.right"),
            half_angle_rad=_f(d, "half_angle_rad", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class GraspContact:
    """One finger of a grasp."""

    region: int
    point: Vec2
    inward_normal: Vec2
    #: Distance of ``point`` from the region's start along the region, px.
    beta_px: float
    cone: FrictionCone
    #: ``(lo, hi)`` in the same measure as ``beta_px``: the finger may sit anywhere in it; None for
    #: rejected grasps.
    independent_range_px: tuple[float, float] | None = None
    #: The contact in the rectified left camera frame, m (stereo plans only).
    point_m: Vec3 | None = None
    #: The inward normal lifted into the object's top plane, unit (stereo plans only).
    normal: Vec3 | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "contact") -> GraspContact:
        d = _obj(value, path)
        rng = d.get("independent_range_px")
        independent: tuple[float, float] | None = None
        if rng is not None:
            lo, hi = _floats(rng, f"{path}.independent_range_px", 2)
            independent = (lo, hi)
        return cls(
            region=_i(d, "region", path),
            point=_vec2(_req(d, "point", path), f"{path}.point"),
            inward_normal=_vec2(_req(d, "inward_normal", path), f"{path}.inward_normal"),
            beta_px=_f(d, "beta_px", path),
            cone=FrictionCone.from_dict(_req(d, "cone", path), f"{path}.cone"),
            independent_range_px=independent,
            point_m=_opt_vec3(d, "point_m", path),
            normal=_opt_vec3(d, "normal", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Quality:
    #: Ferrari-Canny epsilon (L1) at the reported contacts, torque scale rho: scale free.
    epsilon_l1: float
    #: The narrowest independent range, px.
    min_independent_range_px: float
    #: What ``valid`` is sorted by (``epsilon_l1`` or ``min_independent_range_px``).
    score: float
    #: The smallest mu at which the reported contacts still close.
    min_friction: float | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "quality") -> Quality:
        d = _obj(value, path)
        return cls(
            epsilon_l1=_f(d, "epsilon_l1", path),
            min_independent_range_px=_f(d, "min_independent_range_px", path),
            score=_f(d, "score", path),
            min_friction=_opt_f(d, "min_friction", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class JawPose:
    """Where a parallel jaw closes (two-finger grasps in 3-D), camera frame."""

    #: The midpoint of the two contacts, m.
    center_m: Vec3
    #: Unit direction from the first contact to the second.
    closing_axis: Vec3
    #: The distance between the contacts: the jaw opening at contact, m.
    opening_m: float
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "jaws") -> JawPose:
        d = _obj(value, path)
        return cls(
            center_m=_vec3(_req(d, "center_m", path), f"{path}.center_m"),
            closing_axis=_vec3(_req(d, "closing_axis", path), f"{path}.closing_axis"),
            opening_m=_f(d, "opening_m", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Grasp:
    """A triplet of regions (a pair with ``fingers=2``): force-closure (``valid``/``best``) or not
    (``rejected``, with ``reason``)."""

    #: The triplet's position in the order i < j < k (the pair's in i < j): the same in ``valid``,
    #: ``best`` and ``rejected``.
    id: int
    regions: tuple[int, ...]
    force_closure: bool
    contacts: tuple[GraspContact, ...]
    #: Where the three lines of action meet (the certificate; a pair's contact midpoint); None for
    #: rejected grasps.
    focus: Vec2 | None = None
    quality: Quality | None = None
    #: ``degenerate``, ``normals_cannot_balance``, ``no_force_closure``, ``fingers_too_close``,
    #: ``hand_span_exceeded``, and for pairs ``not_antipodal``, ``opening_exceeded``,
    #: ``jaw_collision``; None for force-closure grasps.
    reason: str | None = None
    #: Unit approach direction of the hand, camera frame (3-D plans only).
    approach: Vec3 | None = None
    #: A two-finger grasp's jaw pose (3-D plans only).
    jaws: JawPose | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "grasp") -> Grasp:
        d = _obj(value, path)
        cp = f"{path}.contacts"
        quality = d.get("quality")
        return cls(
            id=_i(d, "id", path),
            regions=_ints(_req(d, "regions", path), f"{path}.regions"),
            force_closure=_b(d, "force_closure", path),
            contacts=tuple(
                GraspContact.from_dict(c, f"{cp}[{i}]")
                for i, c in enumerate(_as_list(_req(d, "contacts", path), cp))
            ),
            focus=_opt_vec2(d, "focus", path),
            quality=None if quality is None else Quality.from_dict(quality, f"{path}.quality"),
            reason=_opt_s(d, "reason", path),
            approach=_opt_vec3(d, "approach", path),
            jaws=None if d.get("jaws") is None else JawPose.from_dict(d["jaws"], f"{path}.jaws"),
            extra=_extra(d, cls),
        )


def _grasps(value: object, path: str) -> tuple[Grasp, ...]:
    return tuple(Grasp.from_dict(g, f"{path}[{i}]") for i, g in enumerate(_as_list(value, path)))


@dataclass(frozen=True, kw_only=True)
class GraspLists:
    #: Every force-closure triplet, sorted by ``quality.score``.
    valid: tuple[Grasp, ...]
    #: The first ``best`` of ``valid``.
    best: tuple[Grasp, ...]
    #: The first ``max_rejected`` failing triplets, in triplet order.
    rejected: tuple[Grasp, ...]
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "grasps") -> GraspLists:
        d = _obj(value, path)
        return cls(
            valid=_grasps(_req(d, "valid", path), f"{path}.valid"),
            best=_grasps(_req(d, "best", path), f"{path}.best"),
            rejected=_grasps(_req(d, "rejected", path), f"{path}.rejected"),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Counts:
    segments: int
    regions: int
    excluded_segments: int
    contour_points: int
    #: Triplets of distinct regions searched (0 with two fingers).
    triplets: int
    #: Every valid triplet (or pair), listed or not.
    valid: int
    #: How many of them ``grasps.valid`` lists (all unless ``max_valid`` is set).
    valid_listed: int
    #: Every rejected triplet, listed or not.
    rejected: int
    #: How many of them ``grasps.rejected`` lists.
    rejected_listed: int
    #: Rejected triplets (or pairs) per reason.
    rejected_by_reason: Mapping[str, int] = field(default_factory=dict, hash=False)
    #: Pairs of distinct regions searched with two fingers (0 with three).
    pairs: int = 0
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "counts") -> Counts:
        d = _obj(value, path)
        rp = f"{path}.rejected_by_reason"
        by_reason = _obj(_req(d, "rejected_by_reason", path), rp)
        return cls(
            segments=_i(d, "segments", path),
            regions=_i(d, "regions", path),
            excluded_segments=_i(d, "excluded_segments", path),
            contour_points=_i(d, "contour_points", path),
            triplets=_i(d, "triplets", path),
            pairs=_opt_i(d, "pairs", path) or 0,
            valid=_i(d, "valid", path),
            valid_listed=_i(d, "valid_listed", path),
            rejected=_i(d, "rejected", path),
            rejected_listed=_i(d, "rejected_listed", path),
            rejected_by_reason={k: _as_int(v, f"{rp}.{k}") for k, v in by_reason.items()},
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Timings:
    """Time per pipeline stage, milliseconds. ``decode``, ``mask`` (the scene's segmentation) and
    ``total`` are wall clock; ``contour`` to ``planning`` are summed over the objects, which are
    planned in parallel, so together they may exceed ``total``."""

    decode: float
    mask: float
    contour: float
    polygon: float
    regions: float
    planning: float
    total: float
    #: Plans with depth (RGB-D, stereo): measuring the objects in 3-D and lifting their grasps
    #: (wall clock); None for plans of a picture alone.
    lift: float | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "timings_ms") -> Timings:
        d = _obj(value, path)
        return cls(
            decode=_f(d, "decode", path),
            mask=_f(d, "mask", path),
            contour=_f(d, "contour", path),
            polygon=_f(d, "polygon", path),
            regions=_f(d, "regions", path),
            planning=_f(d, "planning", path),
            total=_f(d, "total", path),
            lift=_opt_f(d, "lift", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class PlanWarning:
    """Something the caller should know that did not stop the plan (``no_object_found``, ...)."""

    code: str
    message: str
    #: The ``id`` of the object it concerns, when it concerns one.
    object: int | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "warning") -> PlanWarning:
        d = _obj(value, path)
        return cls(
            code=_s(d, "code", path),
            message=_s(d, "message", path),
            object=_opt_i(d, "object", path),
            extra=_extra(d, cls),
        )


def _items(d: Mapping[str, Any], key: str, path: str, parse: Any) -> tuple[Any, ...]:
    p = f"{path}.{key}"
    return tuple(parse(x, f"{p}[{i}]") for i, x in enumerate(_as_list(_req(d, key, path), p)))


@dataclass(frozen=True, kw_only=True)
class SceneObject:
    """One object of the scene and everything planned on it (schema ``SceneObject``)."""

    #: Rank by filled area among every object found, 0 = largest: the same object has the same id
    #: whether a request plans all of them, the largest or the one under ``at``.
    id: int
    area_px: float
    #: Centre of mass, px.
    centroid: Vec2
    #: Main-axis angle from +x towards +y (clockwise as displayed), radians in (-pi/2, pi/2].
    orientation_rad: float
    major_axis_px: float
    minor_axis_px: float
    #: ``(x0, y0, x1, y1)``: pixel edges of the smallest box holding the object (x1, y1 exclusive).
    bbox: tuple[int, int, int, int]
    #: rho: the largest distance from the centre of mass to a polygon vertex, px.
    torque_scale_px: float
    contour: ContourInfo
    segments: tuple[Segment, ...]
    regions: tuple[Region, ...]
    excluded_segments: tuple[ExcludedSegment, ...]
    grasps: GraspLists
    counts: Counts
    #: The client's label value, when the object came from a label-image mask.
    label: int | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "object") -> SceneObject:
        d = _obj(value, path)
        x0, y0, x1, y1 = _ints(_req(d, "bbox", path), f"{path}.bbox", 4)
        return cls(
            id=_i(d, "id", path),
            area_px=_f(d, "area_px", path),
            centroid=_vec2(_req(d, "centroid", path), f"{path}.centroid"),
            orientation_rad=_f(d, "orientation_rad", path),
            major_axis_px=_f(d, "major_axis_px", path),
            minor_axis_px=_f(d, "minor_axis_px", path),
            bbox=(x0, y0, x1, y1),
            torque_scale_px=_f(d, "torque_scale_px", path),
            contour=ContourInfo.from_dict(_req(d, "contour", path), f"{path}.contour"),
            segments=_items(d, "segments", path, Segment.from_dict),
            regions=_items(d, "regions", path, Region.from_dict),
            excluded_segments=_items(d, "excluded_segments", path, ExcludedSegment.from_dict),
            grasps=GraspLists.from_dict(_req(d, "grasps", path), f"{path}.grasps"),
            counts=Counts.from_dict(_req(d, "counts", path), f"{path}.counts"),
            label=_opt_i(d, "label", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class SceneGrasp(Grasp):
    """A grasp of the scene-level ``best`` list: the grasp as in its object's lists (its ``id``,
    ``regions`` and contacts are that object's), naming the object."""

    #: The ``id`` of the object it grasps.
    object: int

    @classmethod
    def from_dict(cls, value: Json, path: str = "best") -> SceneGrasp:
        d = _obj(value, path)
        grasp = Grasp.from_dict(d, path)
        fields = {f: getattr(grasp, f) for f in Grasp.__dataclass_fields__ if f != "extra"}
        return cls(**fields, object=_i(d, "object", path), extra=_extra(d, cls))


@dataclass(frozen=True, kw_only=True)
class SceneCounts:
    """The scene's totals (schema ``SceneCounts``)."""

    #: Objects found (at least ``min_area_px``, after the border rule), planned or not.
    objects_found: int
    #: Objects planned: ``len(objects)``.
    objects_planned: int
    #: Segmented components taken as background because they touch the image's (or roi's) edge.
    border_dropped: int
    #: Sums over the planned objects.
    triplets: int
    valid: int
    rejected: int
    pairs: int = 0
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "counts") -> SceneCounts:
        d = _obj(value, path)
        return cls(
            objects_found=_i(d, "objects_found", path),
            objects_planned=_i(d, "objects_planned", path),
            border_dropped=_i(d, "border_dropped", path),
            triplets=_i(d, "triplets", path),
            pairs=_opt_i(d, "pairs", path) or 0,
            valid=_i(d, "valid", path),
            rejected=_i(d, "rejected", path),
            extra=_extra(d, cls),
        )


def _opt_plane(d: Mapping[str, Any], key: str, path: str) -> Plane | None:
    value = d.get(key)
    return None if value is None else Plane.from_dict(value, f"{path}.{key}")


@dataclass(frozen=True, kw_only=True)
class CameraIntrinsics:
    """A pinhole camera's intrinsics, px: what ``/v1/plan/rgbd`` takes as its ``camera`` part (a
    mapping or a ROS CameraInfo with ``K`` work too) and what the ``scene`` part reports."""

    fx: float
    fy: float
    cx: float
    cy: float
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "camera") -> CameraIntrinsics:
        d = _obj(value, path)
        return cls(
            fx=_f(d, "fx", path),
            fy=_f(d, "fy", path),
            cx=_f(d, "cx", path),
            cy=_f(d, "cy", path),
            extra=_extra(d, cls),
        )

    def to_dict(self) -> dict[str, float]:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}


@dataclass(frozen=True, kw_only=True)
class SceneObject3D:
    """One object of the ``scene`` part, by the same ``id`` as in ``objects``. Every field but
    ``id`` may be None (no depth on the object, or a server that does not report it)."""

    id: int
    #: Centroid of its 3-D points in the camera's optical frame, m.
    centroid_m: Vec3 | None = None
    #: Height of its top above the support plane, m.
    height_m: float | None = None
    top_plane: Plane | None = None
    depth_m: float | None = None
    metres_per_px: float | None = None
    major_axis_m: float | None = None
    minor_axis_m: float | None = None
    #: The finger radius it was planned with, px.
    finger_radius_px: float | None = None
    #: Its pixels, and how many of them have a depth.
    pixels: int | None = None
    depth_pixels: int | None = None
    #: ``depth_pixels / pixels``.
    coverage: float | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "scene_object") -> SceneObject3D:
        d = _obj(value, path)
        return cls(
            id=_i(d, "id", path),
            centroid_m=_opt_vec3(d, "centroid_m", path),
            height_m=_opt_f(d, "height_m", path),
            top_plane=_opt_plane(d, "top_plane", path),
            depth_m=_opt_f(d, "depth_m", path),
            metres_per_px=_opt_f(d, "metres_per_px", path),
            major_axis_m=_opt_f(d, "major_axis_m", path),
            minor_axis_m=_opt_f(d, "minor_axis_m", path),
            finger_radius_px=_opt_f(d, "finger_radius_px", path),
            pixels=_opt_i(d, "pixels", path),
            depth_pixels=_opt_i(d, "depth_pixels", path),
            coverage=_opt_f(d, "coverage", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class SceneInfo:
    """The ``scene`` part of an RGB-D (or stereo) answer: the camera, the support plane and each
    object in 3-D. Every field may be absent (None, or no objects)."""

    camera: CameraIntrinsics | None = None
    #: The plane the objects stand on; None when none was found.
    support_plane: Plane | None = None
    objects: tuple[SceneObject3D, ...] = ()
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "scene") -> SceneInfo:
        d = _obj(value, path)
        camera = d.get("camera")
        objects = d.get("objects")
        op = f"{path}.objects"
        return cls(
            camera=None if camera is None else CameraIntrinsics.from_dict(camera, f"{path}.camera"),
            support_plane=_opt_plane(d, "support_plane", path),
            objects=()
            if objects is None
            else tuple(SceneObject3D.from_dict(o, f"{op}[{i}]") for i, o in enumerate(_as_list(objects, op))),
            extra=_extra(d, cls),
        )

    def object_by_id(self, object_id: int) -> SceneObject3D | None:
        """The scene object with this ``id`` (None when the part does not list it)."""
        return next((o for o in self.objects if o.id == object_id), None)


def _database_fields(d: Mapping[str, Any], path: str, request_id: str | None) -> dict[str, Any]:
    body_id = _opt_s(d, "request_id", path)
    scene = d.get("scene")
    return {
        "scene": None if scene is None else SceneInfo.from_dict(scene, f"{path}.scene"),
        "api_version": _s(d, "api_version", path),
        "image": ImageInfo.from_dict(_req(d, "image", path), f"{path}.image"),
        "params": PlanParams.from_dict(_req(d, "params", path), f"{path}.params"),
        "objects": _items(d, "objects", path, SceneObject.from_dict),
        "best": _items(d, "best", path, SceneGrasp.from_dict),
        "counts": SceneCounts.from_dict(_req(d, "counts", path), f"{path}.counts"),
        "timings_ms": Timings.from_dict(_req(d, "timings_ms", path), f"{path}.timings_ms"),
        "warnings": _items(d, "warnings", path, PlanWarning.from_dict),
        # The body's id and the header's are the same on this server; the body wins if they differ.
        "request_id": body_id if body_id is not None else request_id,
    }


@dataclass(frozen=True, kw_only=True)
class GraspDatabase:
    """The answer of ``/v1/plan`` (api_version ``"2"``): every object planned, each with its
    contour, segments, regions and triplets judged, and the scene's ``best`` grasps across them."""

    api_version: str
    image: ImageInfo
    #: The effective parameters, defaults filled in.
    params: PlanParams
    #: The objects planned, by id; empty when none was (the warnings say why).
    objects: tuple[SceneObject, ...]
    #: The top ``params.best`` valid grasps across all objects, by score (ties by object id, then
    #: region ids), each naming its object.
    best: tuple[SceneGrasp, ...]
    counts: SceneCounts
    timings_ms: Timings
    warnings: tuple[PlanWarning, ...]
    request_id: str | None = None
    #: The scene in 3-D (RGB-D and stereo answers of servers that report it); None otherwise.
    scene: SceneInfo | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, request_id: str | None = None, path: str = "database") -> GraspDatabase:
        d = _obj(value, path)
        return cls(**_database_fields(d, path, request_id), extra=_extra(d, cls))

    @property
    def warning_codes(self) -> tuple[str, ...]:
        return tuple(w.code for w in self.warnings)

    def object_by_id(self, object_id: int) -> SceneObject | None:
        """The planned object with this ``id`` (None when it was not planned)."""
        return next((o for o in self.objects if o.id == object_id), None)


# --- stereo ---


@dataclass(frozen=True, kw_only=True)
class Calibration:
    """Rectified pinhole stereo: focal lengths and principal point in px, baseline in m,
    ``doffs_px`` = cx_right - cx_left. Can be passed back as a calibration."""

    fx: float
    fy: float
    cx: float
    cy: float
    baseline_m: float
    doffs_px: float = 0.0
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "calibration") -> Calibration:
        d = _obj(value, path)
        return cls(
            fx=_f(d, "fx", path),
            fy=_f(d, "fy", path),
            cx=_f(d, "cx", path),
            cy=_f(d, "cy", path),
            baseline_m=_f(d, "baseline_m", path),
            doffs_px=_f(d, "doffs_px", path),
            extra=_extra(d, cls),
        )

    def to_dict(self) -> dict[str, float]:
        return {
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "baseline_m": self.baseline_m,
            "doffs_px": self.doffs_px,
        }


@dataclass(frozen=True, kw_only=True)
class DisparityParams:
    """The matcher's parameters as used (schema ``DisparityParams``)."""

    min_disparity: int
    num_disparities: int
    block_size: int
    p1: int
    p2: int
    #: ``four``, ``five`` or ``eight`` aggregation paths.
    paths: str
    uniqueness_pct: int
    speckle_window_px: int
    speckle_range_px: float
    fill_invalid: bool
    #: None when the left-right check is off.
    lr_max_diff: int | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "disparity") -> DisparityParams:
        d = _obj(value, path)
        return cls(
            min_disparity=_i(d, "min_disparity", path),
            num_disparities=_i(d, "num_disparities", path),
            block_size=_i(d, "block_size", path),
            p1=_i(d, "p1", path),
            p2=_i(d, "p2", path),
            paths=_s(d, "paths", path),
            uniqueness_pct=_i(d, "uniqueness_pct", path),
            speckle_window_px=_i(d, "speckle_window_px", path),
            speckle_range_px=_f(d, "speckle_range_px", path),
            fill_invalid=_b(d, "fill_invalid", path),
            lr_max_diff=_opt_i(d, "lr_max_diff", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class StereoParams:
    disparity: DisparityParams
    #: Margin around the object's box within which disparity is computed, px.
    roi_margin_px: int
    #: The depth parameters (shared with RGB-D): the height band above the support plane an
    #: object's points are taken from, metres.
    min_height_m: float
    max_height_m: float
    finger_radius_m: float | None = None
    #: A parallel jaw's stroke, metres (two fingers; None: not given).
    max_opening_m: float | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "params") -> StereoParams:
        d = _obj(value, path)
        return cls(
            disparity=DisparityParams.from_dict(_req(d, "disparity", path), f"{path}.disparity"),
            roi_margin_px=_i(d, "roi_margin_px", path),
            min_height_m=_f(d, "min_height_m", path),
            max_height_m=_f(d, "max_height_m", path),
            finger_radius_m=_opt_f(d, "finger_radius_m", path),
            max_opening_m=_opt_f(d, "max_opening_m", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class Plane:
    """The fitted top plane: ``normal . X = offset_m``, normal unit and facing the camera."""

    normal: Vec3
    offset_m: float
    #: RMS distance of the inliers from the plane, m.
    rms_m: float
    inliers: int
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "plane") -> Plane:
        d = _obj(value, path)
        return cls(
            normal=_vec3(_req(d, "normal", path), f"{path}.normal"),
            offset_m=_f(d, "offset_m", path),
            rms_m=_f(d, "rms_m", path),
            inliers=_i(d, "inliers", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class StereoTimings:
    """Milliseconds of the stereo stages."""

    decode: float
    segmentation: float
    disparity: float
    lift: float
    planning: float
    total: float
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "timings_ms") -> StereoTimings:
        d = _obj(value, path)
        return cls(
            decode=_f(d, "decode", path),
            segmentation=_f(d, "segmentation", path),
            disparity=_f(d, "disparity", path),
            lift=_f(d, "lift", path),
            planning=_f(d, "planning", path),
            total=_f(d, "total", path),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class StereoInfo:
    """What stereo added to a plan. The 3-D fields are None when no top plane could be fitted (a
    ``no_top_plane`` warning says why)."""

    calibration: Calibration
    params: StereoParams
    #: Fraction of the object's pixels with a valid disparity.
    coverage: float
    object_pixels: int
    #: The finger radius planned with, px (converted from ``finger_radius_m`` when given).
    finger_radius_px: float
    timings_ms: StereoTimings
    depth_m: float | None = None
    #: ``(x0, y0, x1, y1)``: the left-image rectangle the disparity was computed on.
    disparity_roi: tuple[int, ...] | None = None
    major_axis_m: float | None = None
    metres_per_px: float | None = None
    minor_axis_m: float | None = None
    plane: Plane | None = None
    extra: Mapping[str, Any] = _extra_field()

    @classmethod
    def from_dict(cls, value: Json, path: str = "stereo") -> StereoInfo:
        d = _obj(value, path)
        roi = d.get("disparity_roi")
        plane = d.get("plane")
        return cls(
            calibration=Calibration.from_dict(_req(d, "calibration", path), f"{path}.calibration"),
            params=StereoParams.from_dict(_req(d, "params", path), f"{path}.params"),
            coverage=_f(d, "coverage", path),
            object_pixels=_i(d, "object_pixels", path),
            finger_radius_px=_f(d, "finger_radius_px", path),
            timings_ms=StereoTimings.from_dict(_req(d, "timings_ms", path), f"{path}.timings_ms"),
            depth_m=_opt_f(d, "depth_m", path),
            disparity_roi=None if roi is None else _ints(roi, f"{path}.disparity_roi"),
            major_axis_m=_opt_f(d, "major_axis_m", path),
            metres_per_px=_opt_f(d, "metres_per_px", path),
            minor_axis_m=_opt_f(d, "minor_axis_m", path),
            plane=None if plane is None else Plane.from_dict(plane, f"{path}.plane"),
            extra=_extra(d, cls),
        )


@dataclass(frozen=True, kw_only=True)
class StereoDatabase(GraspDatabase):
    """The answer of ``/v1/plan/stereo``: the planar database of one object (the largest, or the one
    under ``at``; contacts of its valid and best grasps, and of the scene's ``best``, with ``point_m``
    and ``normal``, those grasps with ``approach``) plus its ``stereo`` part."""

    stereo: StereoInfo

    @classmethod
    def from_dict(cls, value: Json, request_id: str | None = None, path: str = "database") -> StereoDatabase:
        d = _obj(value, path)
        return cls(
            **_database_fields(d, path, request_id),
            stereo=StereoInfo.from_dict(_req(d, "stereo", path), f"{path}.stereo"),
            extra=_extra(d, cls),
        )


# --- RGB-D ---


@dataclass(frozen=True, kw_only=True)
class RgbdDatabase(GraspDatabase):
    """The answer of ``/v1/plan/rgbd``: the planar database of the objects standing on the support
    plane (ids, outlines and grasps in the colour image, as ``/v1/plan`` gives them), with the
    ``scene`` part (:class:`SceneInfo`) when the server reports it. Contacts carry ``point_m`` and
    ``normal``, grasps ``approach``, where the server lifts them to 3-D."""

    @classmethod
    def from_dict(cls, value: Json, request_id: str | None = None, path: str = "database") -> RgbdDatabase:
        d = _obj(value, path)
        return cls(**_database_fields(d, path, request_id), extra=_extra(d, cls))
