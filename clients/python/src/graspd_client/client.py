"""The HTTP clients: :class:`Client` (blocking) and :class:`AsyncClient` (asyncio), one method per
endpoint of the graspd service, bodies built as the service documents them, answers turned into
typed results, errors into the :mod:`graspd_client.errors` hierarchy.

Both clients share one implementation: each endpoint is a function that builds a :class:`_Call`
(what to send, and how to read the answer) without doing any I/O, and one table of those functions
(:class:`_Endpoints`) gives both clients their methods. The clients themselves only send, sleep and
resend; what is retried and how long to wait is decided in :class:`_Base`, shared by both.

Parameters are passed through by name (``client.plan(png, friction=0.4, best=3)``, or as a mapping
``params={"friction": 0.4}``; a name in both is a ``TypeError``) and validated by the server alone,
so a name it does not know, or a value out of range, comes back as the server's own 422
(``unknown_parameter``, ``invalid_parameter``) with its message. The one exception is
``format``, which each method sets itself (it decides what the answer is): passing it is a
``TypeError``.

Retries: only a 503 that carries ``Retry-After`` (``overloaded``: the server shed the request before
doing any work) after sleeping that long (capped by ``max_retry_wait``), and connection failures
(refused, reset, closed without an answer, connect timeout) after an exponential backoff. Every
endpoint is a pure computation, so resending is safe. Nothing else is retried: not 4xx, not
``plan_timeout`` (a plan over the server's limit would be over it again), not read timeouts.

Images, calibrations and cameras given as paths are read when the call is built, before any
request (also in :class:`AsyncClient`: a local read, not network I/O); pass ``bytes`` to read them
your own way.
"""

from __future__ import annotations

import asyncio
import email.utils
import functools
import inspect
import json
import math
import os
import time
import zlib
from collections.abc import Callable, Coroutine, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Generic, ParamSpec, Self, TypeVar, overload

import httpx

from ._version import __version__
from .errors import GraspdResponseError, GraspdStatusError, status_class, transport_error
from .models import (
    AnalyzeResult,
    Calibration,
    CameraIntrinsics,
    Contact,
    GraspDatabase,
    Health,
    ResponseShapeError,
    RgbdDatabase,
    StereoDatabase,
)
from .png import PNG_SIGNATURE, DisparityMap, PngImage

DEFAULT_URL = "http://127.0.0.1:8080"

T = TypeVar("T")
P = ParamSpec("P")
#: The httpx client a shell sends with, and the transport it takes.
H = TypeVar("H", httpx.Client, httpx.AsyncClient)
X = TypeVar("X", httpx.BaseTransport, httpx.AsyncBaseTransport)

#: An image: its bytes, a path to read, or a binary file object (read once, so retries can resend).
ImageInput = bytes | bytearray | memoryview | str | os.PathLike[str] | IO[bytes]
#: A calibration: a :class:`Calibration` or a mapping (sent as JSON), a ``str`` holding the text
#: (JSON or a Middlebury ``calib.txt``), its ``bytes``, or a :class:`os.PathLike` file to read.
CalibrationInput = Calibration | Mapping[str, Any] | str | bytes | os.PathLike[str]
#: An RGB-D camera's intrinsics: a :class:`CameraIntrinsics` or a mapping (``fx, fy, cx, cy``, or a
#: ROS CameraInfo with ``K``; sent as JSON), a ``str`` or ``bytes`` holding the JSON, or a
#: :class:`os.PathLike` file to read (a ``camera.json``).
CameraInput = CameraIntrinsics | Mapping[str, Any] | str | bytes | os.PathLike[str]
#: A contact for ``analyze``: a :class:`Contact`, a mapping with ``point`` and ``inward_normal``,
#: or a pair ``(point, inward_normal)``.
ContactInput = Contact | Mapping[str, Any] | tuple[Sequence[float], Sequence[float]]

_JSON_ACCEPT = "application/json, application/problem+json"
_PNG_ACCEPT = "image/png, application/problem+json"

# Connection-level failures (connect, read, write or close errors, a connection closed without an
# answer): no answer came, and sending again is safe. Connect timeouts are retried too, in _send.
_RETRYABLE_TRANSPORT = (httpx.NetworkError, httpx.RemoteProtocolError)


def sniff_media_type(data: bytes) -> str:
    """The image media type the server expects for these bytes (by their magic number), or
    ``application/octet-stream`` (the server then sniffs them itself)."""
    if data.startswith(PNG_SIGNATURE):
        return "image/png"
    if data.startswith(b"\xff\xd8\xff"):
        return "image/jpeg"
    if data.startswith(b"BM"):
        return "image/bmp"
    if data.startswith(b"II*\x00") or data.startswith(b"MM\x00*"):
        return "image/tiff"
    if len(data) >= 2 and data[0:1] == b"P" and data[1:2] in (b"1", b"2", b"3", b"4", b"5", b"6"):
        return "image/x-portable-anymap"
    return "application/octet-stream"


def _read_image(value: ImageInput, what: str) -> bytes:
    if isinstance(value, (bytes, bytearray, memoryview)):
        return bytes(value)
    if isinstance(value, (str, os.PathLike)):
        return Path(value).read_bytes()
    read = getattr(value, "read", None)
    if callable(read):
        data = read()
        if isinstance(data, (bytes, bytearray, memoryview)):
            return bytes(data)
        raise TypeError(f"{what}: the file object must be opened in binary mode")
    raise TypeError(f"{what}: expected bytes, a path or a binary file object, not {type(value).__name__}")


def _read_document(value: object, model: type[Calibration] | type[CameraIntrinsics], what: str) -> bytes:
    """A calibration or camera part's bytes: the model or a mapping as JSON, text, bytes, or a file."""
    if isinstance(value, model):
        return json.dumps(value.to_dict()).encode()
    if isinstance(value, Mapping):
        return json.dumps(dict(value)).encode()
    if isinstance(value, str):
        return value.encode()
    if isinstance(value, bytes):
        return value
    if isinstance(value, os.PathLike):
        return Path(value).read_bytes()
    raise TypeError(f"{what}, not {type(value).__name__}")


def _read_calibration(value: CalibrationInput) -> bytes:
    return _read_document(
        value, Calibration, "calibration: expected a Calibration, a mapping, text, bytes or a path"
    )


def _read_camera(value: CameraInput) -> bytes:
    return _read_document(
        value, CameraIntrinsics, "camera: expected CameraIntrinsics, a mapping, JSON text, bytes or a path"
    )


def _query_value(value: object) -> str:
    """A parameter as query-string text, the way the command line would spell it."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        # float's repr is the shortest text that reads back to the same number ('0.4', 'inf',
        # 'nan'); float() first, because subclasses (numpy's float64) repr themselves otherwise.
        return repr(float(value))
    if isinstance(value, (list, tuple)):
        return ",".join(_query_value(v) for v in value)
    return str(value)


def _json_value(value: object) -> object:
    """A parameter for the ``params`` JSON part. JSON has no NaN or infinity: those go as text,
    which the server reads as the number and refuses as out of range (422), as in the query."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(float(value))
    if isinstance(value, (list, tuple)):
        return [_json_value(v) for v in value]
    return value


def _merge(params: Mapping[str, Any] | None, more: Mapping[str, Any]) -> dict[str, Any]:
    """``params=`` (a mapping, for names computed at run time) and the keyword parameters."""
    merged = dict(params or {})
    both = sorted(set(merged) & set(more))
    if both:
        raise TypeError(f"parameter(s) {', '.join(both)} given both in params= and as keywords")
    merged.update(more)
    return merged


def _check_params(params: Mapping[str, Any]) -> dict[str, Any]:
    if "format" in params:
        raise TypeError(
            "`format` is chosen by the method: plan()/plan_stereo()/plan_rgbd() give JSON, "
            "plan_overlay()/plan_stereo_overlay()/plan_rgbd_overlay() the PNG, disparity(color=...) the map"
        )
    # None means "the server's default": the parameter is not sent.
    return {k: v for k, v in params.items() if v is not None}


def _parse_retry_after(value: str | None) -> float | None:
    if value is None:
        return None
    value = value.strip()
    try:
        seconds = float(value)
    except ValueError:
        try:
            when = email.utils.parsedate_to_datetime(value)
        except (TypeError, ValueError):
            return None
        if when.tzinfo is None:
            when = when.replace(tzinfo=UTC)
        seconds = (when - datetime.now(UTC)).total_seconds()
    return max(0.0, seconds) if math.isfinite(seconds) else None


def _media_type(response: httpx.Response) -> str:
    value: str = response.headers.get("content-type", "")
    return value.split(";")[0].strip().lower()


def _error_from(response: httpx.Response) -> GraspdStatusError:
    header_id = response.headers.get("x-request-id")
    retry_after = _parse_retry_after(response.headers.get("retry-after"))
    if _media_type(response) in ("application/problem+json", "application/json"):
        try:
            body = response.json()
        except ValueError:
            body = None
        code = body.get("code") if isinstance(body, dict) else None
        if isinstance(body, dict) and isinstance(code, str):
            body_id = body.get("request_id")
            return status_class(response.status_code)(
                status=response.status_code,
                code=code,
                title=str(body.get("title", "")),
                detail=str(body.get("detail", "")),
                request_id=body_id if isinstance(body_id, str) else header_id,
                retry_after=retry_after,
                problem=body,
            )
    text = response.text.strip()
    if len(text) > 300:
        text = text[:297] + "..."
    return status_class(response.status_code)(
        status=response.status_code,
        code="http_error",
        title=f"HTTP {response.status_code} without a problem+json body",
        detail=text or response.reason_phrase,
        request_id=header_id,
        retry_after=retry_after,
    )


def _invalid(response: httpx.Response, detail: str) -> GraspdResponseError:
    return GraspdResponseError(
        status=response.status_code,
        code="invalid_response",
        title="The response does not follow the service's contract",
        detail=detail,
        request_id=response.headers.get("x-request-id"),
    )



def _parse_json(build: Callable[[object, str | None], T]) -> Callable[[httpx.Response], T]:
    """The reader of a JSON answer: its media type, its JSON, then ``build`` (a ``from_dict``)."""

    def parse(response: httpx.Response) -> T:
        if _media_type(response) != "application/json":
            raise _invalid(
                response, f"expected application/json, got {_media_type(response) or 'no content type'}"
            )
        try:
            body = response.json()
        except ValueError as e:
            raise _invalid(response, f"the body is not JSON: {e}") from e
        try:
            return build(body, response.headers.get("x-request-id"))
        except ResponseShapeError as e:
            raise _invalid(response, str(e)) from e

    return parse


def _parse_png(response: httpx.Response) -> PngImage:
    if _media_type(response) != "image/png" or not response.content.startswith(PNG_SIGNATURE):
        raise _invalid(response, f"expected a PNG, got {_media_type(response) or 'no content type'}")
    try:
        return PngImage(response.content, request_id=response.headers.get("x-request-id"))
    except ValueError as e:
        raise _invalid(response, str(e)) from e


def _parse_text(response: httpx.Response) -> str:
    return response.text


def _parse_openapi(response: httpx.Response) -> dict[str, Any]:
    try:
        doc = response.json()
    except ValueError as e:
        raise _invalid(response, f"the OpenAPI document is not JSON: {e}") from e
    if not isinstance(doc, dict):
        raise _invalid(response, "the OpenAPI document is not a JSON object")
    return doc


def _parse_disparity_map(response: httpx.Response) -> DisparityMap:
    png = _parse_png(response)
    try:
        return DisparityMap.from_png16(bytes(png), request_id=png.request_id)
    except (ValueError, zlib.error) as e:
        raise GraspdResponseError(
            200,
            "invalid_response",
            "The disparity map could not be decoded",
            str(e),
            png.request_id,
        ) from e


_Files = list[tuple[str, tuple[str | None, bytes, str]]]


@dataclass(frozen=True)
class _Call(Generic[T]):
    """One request to make, described without doing it (sans-IO): everything to build the
    ``httpx.Request`` (again for each attempt: a multipart body is a stream, read once), and the
    function that turns a success into the result."""

    method: str
    path: str
    parse: Callable[[httpx.Response], T]
    request_id: str | None
    #: Seconds for this call; None: the client's ``timeout``.
    timeout: float | None
    accept: str = _JSON_ACCEPT
    query: Sequence[tuple[str, str]] = ()
    content: bytes | None = None
    content_type: str | None = None
    files: _Files | None = None
    #: What to add to ``query`` to ask for the overlay PNG instead (besides ``Accept``).
    png_query: Sequence[tuple[str, str]] = ()

    @property
    def headers(self) -> dict[str, str]:
        headers = {"Accept": self.accept}
        if self.content_type is not None:
            headers["Content-Type"] = self.content_type
        if self.request_id is not None:
            headers["X-Request-Id"] = self.request_id
        return headers

    def overlay(self) -> _Call[PngImage]:
        """The same request asking for the overlay PNG."""
        query = [*self.query, *self.png_query]
        return _Call(**{**vars(self), "parse": _parse_png, "accept": _PNG_ACCEPT, "query": query})


def _overlay_of(build: Callable[P, _Call[Any]], doc: str) -> Callable[P, _Call[PngImage]]:
    """The endpoint function that makes ``build``'s request for the overlay PNG."""

    @functools.wraps(build)
    def overlay(*args: P.args, **kwargs: P.kwargs) -> _Call[PngImage]:
        return build(*args, **kwargs).overlay()

    overlay.__name__ = overlay.__qualname__ = f"{build.__name__}_overlay"
    overlay.__doc__ = doc
    overlay.__signature__ = inspect.signature(build).replace(  # type: ignore[attr-defined]
        return_annotation="_Call[PngImage]"
    )
    return overlay


# --- the endpoints: one function each, shared by Client and AsyncClient ---


def _plan(
    image: ImageInput,
    mask: ImageInput | None = None,
    *,
    background: ImageInput | None = None,
    params: Mapping[str, Any] | None = None,
    multipart: bool = False,
    content_type: str | None = None,
    request_id: str | None = None,
    timeout: float | None = None,
    **more_params: Any,
) -> _Call[GraspDatabase]:
    """``POST /v1/plan``: the grasp database of every object in ``image`` (``objects=``,
    ``at=(x, y)``, ``max_objects=``, ``border_objects=`` choose which are planned).

    Without a mask or a background the image is the raw body (its media type sniffed from its
    bytes, or ``content_type``) and the parameters go in the query string; with either, or with
    ``multipart=True``, the body is a form with parts ``image``, ``mask`` (a label image: each
    distinct non-zero value one object), ``background`` (the empty scene, same size) and
    ``params`` (JSON).
    """
    sent = _check_params(_merge(params, more_params))
    data = _read_image(image, "image")
    media_type = content_type or sniff_media_type(data)
    parse = _parse_json(GraspDatabase.from_dict)
    # /v1/plan negotiates on Accept (the stereo endpoint only reads ?format=png).
    if mask is None and background is None and not multipart:
        query = [(name, _query_value(value)) for name, value in sent.items()]
        return _Call(
            "POST",
            "/v1/plan",
            parse,
            request_id,
            timeout,
            query=query,
            content=data,
            content_type=media_type,
        )
    files: _Files = [("image", ("image", data, media_type))]
    for name, value in (("mask", mask), ("background", background)):
        if value is not None:
            part = _read_image(value, name)
            files.append((name, (name, part, sniff_media_type(part))))
    _add_params_part(files, sent)
    return _Call("POST", "/v1/plan", parse, request_id, timeout, files=files)



def _plan_stereo(
    left: ImageInput,
    right: ImageInput,
    calibration: CalibrationInput,
    *,
    params: Mapping[str, Any] | None = None,
    request_id: str | None = None,
    timeout: float | None = None,
    **more_params: Any,
) -> _Call[StereoDatabase]:
    """``POST /v1/plan/stereo``: plan in the left image of a rectified pair, contacts in 3-D.
    ``params`` holds planar and stereo parameters alike (``num_disparities``,
    ``finger_radius_m``, ...)."""
    sent = _check_params(_merge(params, more_params))
    files = _pair_parts(left, right)
    files.append(("calibration", (None, _read_calibration(calibration), "text/plain")))
    _add_params_part(files, sent)
    parse = _parse_json(StereoDatabase.from_dict)
    # The stereo endpoint reads ?format=png (and not Accept) for the overlay.
    png_query = [("format", "png")]
    return _Call("POST", "/v1/plan/stereo", parse, request_id, timeout, files=files, png_query=png_query)



def _plan_rgbd(
    color: ImageInput,
    depth: ImageInput,
    camera: CameraInput,
    *,
    background: ImageInput | None = None,
    params: Mapping[str, Any] | None = None,
    request_id: str | None = None,
    timeout: float | None = None,
    **more_params: Any,
) -> _Call[RgbdDatabase]:
    """``POST /v1/plan/rgbd``: plan the objects standing on the support plane of a colour image
    and the depth registered to it (16-bit grey PNG, ``depth_scale_m`` metres per unit,
    millimetres by default, 0 = no data), with the colour camera's intrinsics. ``params``
    holds planar and RGB-D parameters alike (``depth_scale_m``, ``min_height_m``,
    ``max_height_m``, ``at``, ``best``, ...). ``background`` is an optional depth image of the
    empty scene (same camera, size and scale): only what stands in front of it is object.
    Refusals of the frame itself: 422 ``depth_size_mismatch``, ``invalid_depth``,
    ``invalid_camera``, ``background_size_mismatch``."""
    sent = _check_params(_merge(params, more_params))
    color_data = _read_image(color, "color")
    depth_data = _read_image(depth, "depth")
    files: _Files = [
        ("color", ("color", color_data, sniff_media_type(color_data))),
        ("depth", ("depth", depth_data, sniff_media_type(depth_data))),
        ("camera", (None, _read_camera(camera), "application/json")),
    ]
    if background is not None:
        empty = _read_image(background, "background")
        files.append(("background", ("background", empty, sniff_media_type(empty))))
    _add_params_part(files, sent)
    parse = _parse_json(RgbdDatabase.from_dict)
    return _Call("POST", "/v1/plan/rgbd", parse, request_id, timeout, files=files)



def _disparity(
    left: ImageInput,
    right: ImageInput,
    *,
    color: bool = False,
    params: Mapping[str, Any] | None = None,
    request_id: str | None = None,
    timeout: float | None = None,
    **more_params: Any,
) -> _Call[PngImage]:
    """``POST /v1/disparity``: the left image's disparity map as PNG, 16-bit grey with value =
    round(disparity x 256) and 0 = none (decode it with :meth:`disparity_map`); with
    ``color=True`` a false-colour picture with a scale bar below it. Takes stereo parameters
    only; the endpoint takes no calibration."""
    files = _pair_parts(left, right)
    _add_params_part(files, _check_params(_merge(params, more_params)))
    query = [("format", "color")] if color else []
    return _Call(
        "POST", "/v1/disparity", _parse_png, request_id, timeout, _PNG_ACCEPT, query=query, files=files
    )


def _disparity_map(
    left: ImageInput,
    right: ImageInput,
    *,
    params: Mapping[str, Any] | None = None,
    request_id: str | None = None,
    timeout: float | None = None,
    **more_params: Any,
) -> _Call[DisparityMap]:
    """:meth:`disparity`'s 16-bit map, decoded: ``map.disparity(x, y)`` in px or None."""
    call = _disparity(left, right, params=_merge(params, more_params), request_id=request_id, timeout=timeout)
    return _Call(**{**vars(call), "parse": _parse_disparity_map})


def _analyze(
    contacts: Sequence[ContactInput],
    mu: float,
    com: Sequence[float],
    rho: float | None = None,
    *,
    request_id: str | None = None,
    timeout: float | None = None,
    **fields: Any,
) -> _Call[AnalyzeResult]:
    """``POST /v1/analyze``: force closure, epsilon (L1), focus and the smallest closing mu of
    contacts given directly. ``rho`` defaults (server side) to the largest distance from
    ``com`` to a contact. Extra ``fields`` are sent as they are (the server refuses unknown
    ones with 400 ``malformed_json``)."""
    body: dict[str, Any] = {
        "contacts": [_contact_dict(c) for c in contacts],
        "mu": mu,
        "com": list(com),
    }
    if rho is not None:
        body["rho"] = rho
    body.update(fields)
    return _Call(
        "POST",
        "/v1/analyze",
        _parse_json(AnalyzeResult.from_dict),
        request_id,
        timeout,
        content=json.dumps(body).encode(),
        content_type="application/json",
    )


def _healthz(*, request_id: str | None = None, timeout: float | None = None) -> _Call[Health]:
    """``GET /healthz``: liveness and the admission counters."""
    return _Call("GET", "/healthz", _parse_json(Health.from_dict), request_id, timeout)


def _readyz(*, request_id: str | None = None, timeout: float | None = None) -> _Call[Health]:
    """``GET /readyz``: the health while taking plans; raises ``shutting_down`` (503) once the
    server drains."""
    return _Call("GET", "/readyz", _parse_json(Health.from_dict), request_id, timeout)


def _metrics(*, request_id: str | None = None, timeout: float | None = None) -> _Call[str]:
    """``GET /metrics``: the Prometheus text exposition."""
    return _Call("GET", "/metrics", _parse_text, request_id, timeout, "text/plain")


def _openapi(*, request_id: str | None = None, timeout: float | None = None) -> _Call[dict[str, Any]]:
    """``GET /openapi.json``: the served OpenAPI 3.1 document."""
    return _Call("GET", "/openapi.json", _parse_openapi, request_id, timeout)


# The overlays: the same requests asking for the PNG.
_plan_overlay = _overlay_of(
    _plan, """``POST /v1/plan`` with ``Accept: image/png``: the overlay (image, legend to its right)."""
)
_plan_stereo_overlay = _overlay_of(
    _plan_stereo, """``POST /v1/plan/stereo?format=png``: the overlay of the left image."""
)
_plan_rgbd_overlay = _overlay_of(
    _plan_rgbd, """``POST /v1/plan/rgbd`` with ``Accept: image/png``: the overlay of the colour image."""
)


# --- request building ---


def _pair_parts(left: ImageInput, right: ImageInput) -> _Files:
    left_data = _read_image(left, "left")
    right_data = _read_image(right, "right")
    return [
        ("left", ("left", left_data, sniff_media_type(left_data))),
        ("right", ("right", right_data, sniff_media_type(right_data))),
    ]


def _add_params_part(files: _Files, params: Mapping[str, Any]) -> None:
    if params:
        text = json.dumps({k: _json_value(v) for k, v in params.items()})
        files.append(("params", (None, text.encode(), "application/json")))


# --- the clients: configuration and retry decisions shared, I/O in two thin shells ---


class _Endpoint(Generic[P, T]):
    """A method of both clients made from one endpoint function: on a :class:`Client` it returns
    the result, on an :class:`AsyncClient` a coroutine of it. The function builds the call, the
    client's ``_run`` sends it."""

    def __init__(self, build: Callable[P, _Call[T]]) -> None:
        self._build = build
        self.__doc__ = build.__doc__
        self.__name__ = build.__name__.lstrip("_")
        self.__wrapped__ = build
        # For help() and inspect: the builder's parameters, returning what the method returns.
        signature = inspect.signature(build)
        result = str(signature.return_annotation).removeprefix("_Call[").removesuffix("]")
        self._sync_signature = signature.replace(return_annotation=result)
        self._async_signature = signature.replace(return_annotation=f"Coroutine[Any, Any, {result}]")
        self.__signature__ = self._sync_signature

    def __call__(self, client: _Base[Any, Any], /, *args: Any, **kwargs: Any) -> Any:
        """Called on the class: ``Client.plan(client, image)``, as a plain method would be."""
        return client._run(self._build(*args, **kwargs))

    @overload
    def __get__(self, client: None, owner: type[Any]) -> Self: ...

    @overload
    def __get__(self, client: Client, owner: type[Any]) -> Callable[P, T]: ...

    @overload
    def __get__(self, client: AsyncClient, owner: type[Any]) -> Callable[P, Coroutine[Any, Any, T]]: ...

    def __get__(self, client: _Base[Any, Any] | None, owner: type[Any]) -> Any:
        if client is None:
            return self
        build, run = self._build, client._run

        @functools.wraps(build)
        def method(*args: P.args, **kwargs: P.kwargs) -> Any:
            return run(build(*args, **kwargs))

        method.__name__ = self.__name__
        method.__qualname__ = f"{type(client).__name__}.{self.__name__}"
        signature = self._async_signature if isinstance(client, AsyncClient) else self._sync_signature
        method.__signature__ = signature  # type: ignore[attr-defined]
        return method


class _Endpoints:
    """The methods of both clients (the functions above; their docs are the methods' docs)."""

    plan = _Endpoint(_plan)
    plan_overlay = _Endpoint(_plan_overlay)
    plan_stereo = _Endpoint(_plan_stereo)
    plan_stereo_overlay = _Endpoint(_plan_stereo_overlay)
    plan_rgbd = _Endpoint(_plan_rgbd)
    plan_rgbd_overlay = _Endpoint(_plan_rgbd_overlay)
    disparity = _Endpoint(_disparity)
    disparity_map = _Endpoint(_disparity_map)
    analyze = _Endpoint(_analyze)
    healthz = _Endpoint(_healthz)
    readyz = _Endpoint(_readyz)
    metrics = _Endpoint(_metrics)
    openapi = _Endpoint(_openapi)


class _Base(Generic[H, X]):
    """What both clients share: the options, building each attempt's request, and the decision
    after each attempt (the result, a wait before the next attempt, or the error)."""

    def __init__(
        self,
        base_url: str | None = None,
        *,
        api_key: str | None = None,
        timeout: float | None = 30.0,
        retries: int = 2,
        max_retry_wait: float = 10.0,
        backoff: float = 0.2,
        http_client: H | None = None,
        transport: X | None = None,
    ) -> None:
        if retries < 0:
            raise ValueError("retries must be >= 0")
        if max_retry_wait < 0 or backoff < 0:
            raise ValueError("max_retry_wait and backoff must be >= 0")
        if http_client is not None and transport is not None:
            raise TypeError("give http_client= or transport=, not both (set the transport on your client)")
        self.base_url = (base_url or os.environ.get("GRASPD_URL") or DEFAULT_URL).rstrip("/")
        if api_key is None:
            api_key = os.environ.get("GRASPD_API_KEY") or None
        self.timeout = timeout
        self.retries = retries
        self.max_retry_wait = max_retry_wait
        self.backoff = backoff
        self._headers = {"User-Agent": f"graspd-client/{__version__}"}
        if api_key is not None:
            self._headers["Authorization"] = f"Bearer {api_key}"
        #: A client given by the caller stays the caller's to close.
        self._owns_http = http_client is None
        self._http: H = http_client if http_client is not None else self._new_http(transport)

    def _new_http(self, transport: X | None) -> H:
        raise NotImplementedError

    def _run(self, call: _Call[T]) -> Any:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.base_url!r}, retries={self.retries}, timeout={self.timeout!r})"

    def _request(self, call: _Call[Any]) -> httpx.Request:
        return self._http.build_request(
            call.method,
            self.base_url + call.path,
            params=list(call.query),
            content=call.content,
            files=call.files,
            headers={**self._headers, **call.headers},
            timeout=self.timeout if call.timeout is None else call.timeout,
        )

    def _after_failure(self, call: _Call[Any], error: httpx.HTTPError, attempt: int) -> float:
        """No answer to attempt ``attempt`` (0 first): the wait before the next one, or raises."""
        connect_failed = isinstance(error, (*_RETRYABLE_TRANSPORT, httpx.ConnectTimeout))
        if connect_failed and attempt < self.retries:
            return self._capped(self.backoff * 2**attempt)
        if isinstance(error, httpx.TimeoutException):
            seconds = self.timeout if call.timeout is None else call.timeout
            detail = f"{call.method} {call.path}: {type(error).__name__} after {seconds} s: {error}"
            raise transport_error("timeout", detail, call.request_id) from error
        detail = f"{call.method} {self.base_url}{call.path}: {type(error).__name__}: {error}"
        raise transport_error("transport", detail, call.request_id) from error

    def _after_refusal(self, response: httpx.Response, attempt: int) -> float:
        """An error answer to attempt ``attempt``: the wait before the next one, or raises."""
        error = _error_from(response)
        if error.status == 503 and error.retry_after is not None and attempt < self.retries:
            return self._capped(error.retry_after)
        raise error

    def _capped(self, seconds: float) -> float:
        return min(max(0.0, seconds), self.max_retry_wait)


class Client(_Endpoints, _Base[httpx.Client, httpx.BaseTransport]):
    """A blocking client of one graspd server.

    Options (all keyword-only but ``base_url``):

    * ``base_url``: the server (default ``$GRASPD_URL``, else ``http://127.0.0.1:8080``);
    * ``api_key``: sent as ``Authorization: Bearer`` (default ``$GRASPD_API_KEY``, else none);
    * ``timeout`` (seconds, httpx semantics: for connecting, and for each read and write; None = no
      limit) is the default of every request; each method takes its own ``timeout=`` too;
    * ``retries`` is how many times a request may be sent again (0: never), see the module doc;
      ``max_retry_wait`` caps one wait, whatever ``Retry-After`` says; ``backoff`` is the first
      wait after a connection failure, doubled each time;
    * ``http_client``: an ``httpx.Client`` of your own (proxies, TLS, event hooks for tracing); the
      requests go to ``base_url`` with this client's headers and timeouts added per request, and
      closing this client leaves yours open;
    * ``transport``: an ``httpx.BaseTransport`` for the client made here (``httpx.MockTransport``
      in tests, ``httpx.HTTPTransport(uds=...)``, ...).

    Use it as a context manager, or call :meth:`close`. One client may be shared between threads
    (its httpx.Client can be).
    """

    def _new_http(self, transport: httpx.BaseTransport | None) -> httpx.Client:
        return httpx.Client(transport=transport)

    def _run(self, call: _Call[T]) -> T:
        attempt = 0
        while True:
            try:
                response = self._http.send(self._request(call))
            except httpx.HTTPError as e:
                wait = self._after_failure(call, e, attempt)
            else:
                if response.status_code < 400:
                    return call.parse(response)
                wait = self._after_refusal(response, attempt)
            time.sleep(wait)
            attempt += 1

    def close(self) -> None:
        if self._owns_http:
            self._http.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class AsyncClient(_Endpoints, _Base[httpx.AsyncClient, httpx.AsyncBaseTransport]):
    """The asyncio client: the same options and methods as :class:`Client`, each method a
    coroutine (``db = await client.plan(png)``). ``http_client`` is an ``httpx.AsyncClient``,
    ``transport`` an ``httpx.AsyncBaseTransport``; waits between attempts are ``asyncio.sleep``,
    so a cancelled task stops waiting at once.

    Use it as ``async with``, or ``await client.aclose()``. Share one client between the tasks of
    one event loop.
    """

    def _new_http(self, transport: httpx.AsyncBaseTransport | None) -> httpx.AsyncClient:
        return httpx.AsyncClient(transport=transport)

    async def _run(self, call: _Call[T]) -> T:
        attempt = 0
        while True:
            try:
                response = await self._http.send(self._request(call))
            except httpx.HTTPError as e:
                wait = self._after_failure(call, e, attempt)
            else:
                if response.status_code < 400:
                    return call.parse(response)
                wait = self._after_refusal(response, attempt)
            await asyncio.sleep(wait)
            attempt += 1

    async def aclose(self) -> None:
        if self._owns_http:
            await self._http.aclose()

    async def __aenter__(self) -> Self:
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.aclose()


def _contact_dict(contact: ContactInput) -> dict[str, Any]:
    if isinstance(contact, Contact):
        return contact.to_dict()
    if isinstance(contact, Mapping):
        return dict(contact)
    point, normal = contact
    return {"point": list(point), "inward_normal": list(normal)}
