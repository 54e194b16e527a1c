"""The HTTP client: one method per endpoint of the graspd service, bodies built as the service
documents them, answers turned into typed results, errors into :class:`GraspdError`.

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
"""

from __future__ import annotations

import email.utils
import json
import math
import os
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import IO, Any, TypeVar

import httpx

from ._version import __version__
from .errors import GraspdError, GraspdTransportError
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


def _read_calibration(value: CalibrationInput) -> bytes:
    if isinstance(value, Calibration):
        return json.dumps(value.to_dict()).encode()
    if isinstance(value, Mapping):
        return json.dumps(dict(value)).encode()
    if isinstance(value, str):
        return value.encode()
    if isinstance(value, bytes):
        return value
    if isinstance(value, os.PathLike):
        return Path(value).read_bytes()
    raise TypeError(
        f"calibration: expected a Calibration, a mapping, text, bytes or a path, not {type(value).__name__}"
    )


def _read_camera(value: CameraInput) -> bytes:
    if isinstance(value, CameraIntrinsics):
        return json.dumps(value.to_dict()).encode()
    if isinstance(value, Mapping):
        return json.dumps(dict(value)).encode()
    if isinstance(value, str):
        return value.encode()
    if isinstance(value, bytes):
        return value
    if isinstance(value, os.PathLike):
        return Path(value).read_bytes()
    raise TypeError(
        f"camera: expected CameraIntrinsics, a mapping, JSON text, bytes or a path, "
        f"not {type(value).__name__}"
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


def _error_from(response: httpx.Response) -> GraspdError:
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
            return GraspdError(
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
    return GraspdError(
        status=response.status_code,
        code="http_error",
        title=f"HTTP {response.status_code} without a problem+json body",
        detail=text or response.reason_phrase,
        request_id=header_id,
        retry_after=retry_after,
    )


def _invalid(response: httpx.Response, detail: str) -> GraspdError:
    return GraspdError(
        status=response.status_code,
        code="invalid_response",
        title="The response does not follow the service's contract",
        detail=detail,
        request_id=response.headers.get("x-request-id"),
    )


class Client:
    """A client of one graspd server.

    ``timeout`` (seconds, httpx semantics: for connecting, and for each read and write; None = no
    limit) is the default of every request; each method takes its own ``timeout=`` too.
    ``retries`` is how many times a request may be sent again (0: never), see the module doc;
    ``max_retry_wait`` caps one wait, whatever ``Retry-After`` says; ``backoff`` is the first wait
    after a connection failure, doubled each time.

    Use it as a context manager, or call :meth:`close`. One client may be shared between threads
    (its httpx.Client can be).
    """

    def __init__(
        self,
        base_url: str = DEFAULT_URL,
        api_key: str | None = None,
        timeout: float | None = 30.0,
        retries: int = 2,
        *,
        max_retry_wait: float = 10.0,
        backoff: float = 0.2,
    ) -> None:
        if retries < 0:
            raise ValueError("retries must be >= 0")
        if max_retry_wait < 0 or backoff < 0:
            raise ValueError("max_retry_wait and backoff must be >= 0")
        self.base_url = base_url.rstrip("/")
        self.timeout = timeout
        self.retries = retries
        self.max_retry_wait = max_retry_wait
        self.backoff = backoff
        headers = {"User-Agent": f"graspd-client/{__version__}"}
        if api_key is not None:
            headers["Authorization"] = f"Bearer {api_key}"
        self._http = httpx.Client(base_url=self.base_url, headers=headers, timeout=timeout)

    def __repr__(self) -> str:
        return f"Client({self.base_url!r}, retries={self.retries}, timeout={self.timeout!r})"

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # --- planning ---

    def plan(
        self,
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
    ) -> GraspDatabase:
        """``POST /v1/plan``: the grasp database of every object in ``image`` (``objects=``,
        ``at=(x, y)``, ``max_objects=``, ``border_objects=`` choose which are planned).

        Without a mask or a background the image is the raw body (its media type sniffed from its
        bytes, or ``content_type``) and the parameters go in the query string; with either, or with
        ``multipart=True``, the body is a form with parts ``image``, ``mask`` (a label image: each
        distinct non-zero value one object), ``background`` (the empty scene, same size) and
        ``params`` (JSON).
        """
        merged = _merge(params, more_params)
        parts = _ImageParts(image, mask, background, content_type)
        response = self._plan(parts, multipart, request_id, timeout, merged, False)
        return self._parse(response, GraspDatabase.from_dict)

    def plan_overlay(
        self,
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
    ) -> PngImage:
        """``POST /v1/plan`` with ``Accept: image/png``: the overlay (image, legend to its right)."""
        merged = _merge(params, more_params)
        parts = _ImageParts(image, mask, background, content_type)
        response = self._plan(parts, multipart, request_id, timeout, merged, True)
        return self._png(response)

    def plan_stereo(
        self,
        left: ImageInput,
        right: ImageInput,
        calibration: CalibrationInput,
        *,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> StereoDatabase:
        """``POST /v1/plan/stereo``: plan in the left image of a rectified pair, contacts in 3-D.
        ``params`` holds planar and stereo parameters alike (``num_disparities``,
        ``finger_radius_m``, ...)."""
        merged = _merge(params, more_params)
        response = self._stereo(left, right, calibration, request_id, timeout, merged, False)
        return self._parse(response, StereoDatabase.from_dict)

    def plan_stereo_overlay(
        self,
        left: ImageInput,
        right: ImageInput,
        calibration: CalibrationInput,
        *,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> PngImage:
        """``POST /v1/plan/stereo?format=png``: the overlay of the left image."""
        merged = _merge(params, more_params)
        response = self._stereo(left, right, calibration, request_id, timeout, merged, True)
        return self._png(response)

    def plan_rgbd(
        self,
        color: ImageInput,
        depth: ImageInput,
        camera: CameraInput,
        *,
        background: ImageInput | None = None,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> RgbdDatabase:
        """``POST /v1/plan/rgbd``: plan the objects standing on the support plane of a colour image
        and the depth registered to it (16-bit grey PNG, ``depth_scale_m`` metres per unit,
        millimetres by default, 0 = no data), with the colour camera's intrinsics. ``params``
        holds planar and RGB-D parameters alike (``depth_scale_m``, ``min_height_m``,
        ``max_height_m``, ``at``, ``best``, ...). ``background`` is an optional depth image of the
        empty scene (same camera, size and scale): only what stands in front of it is object.
        Refusals of the frame itself: 422 ``depth_size_mismatch``, ``invalid_depth``,
        ``invalid_camera``, ``background_size_mismatch``."""
        merged = _merge(params, more_params)
        response = self._rgbd(color, depth, camera, background, request_id, timeout, merged, False)
        return self._parse(response, RgbdDatabase.from_dict)

    def plan_rgbd_overlay(
        self,
        color: ImageInput,
        depth: ImageInput,
        camera: CameraInput,
        *,
        background: ImageInput | None = None,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> PngImage:
        """``POST /v1/plan/rgbd`` with ``Accept: image/png``: the overlay of the colour image."""
        merged = _merge(params, more_params)
        response = self._rgbd(color, depth, camera, background, request_id, timeout, merged, True)
        return self._png(response)

    def disparity(
        self,
        left: ImageInput,
        right: ImageInput,
        *,
        color: bool = False,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> PngImage:
        """``POST /v1/disparity``: the left image's disparity map as PNG, 16-bit grey with value =
        round(disparity x 256) and 0 = none (decode it with :meth:`disparity_map`); with
        ``color=True`` a false-colour picture with a scale bar below it. Takes stereo parameters
        only; the endpoint takes no calibration."""
        files = self._pair_parts(left, right)
        self._add_params_part(files, _check_params(_merge(params, more_params)))
        query = [("format", "color")] if color else []
        response = self._send(
            "POST",
            "/v1/disparity",
            query=query,
            files=files,
            accept=_PNG_ACCEPT,
            request_id=request_id,
            timeout=timeout,
        )
        return self._png(response)

    def disparity_map(
        self,
        left: ImageInput,
        right: ImageInput,
        *,
        params: Mapping[str, Any] | None = None,
        request_id: str | None = None,
        timeout: float | None = None,
        **more_params: Any,
    ) -> DisparityMap:
        """:meth:`disparity`'s 16-bit map, decoded: ``map.disparity(x, y)`` in px or None."""
        png = self.disparity(
            left, right, params=_merge(params, more_params), request_id=request_id, timeout=timeout
        )
        try:
            return DisparityMap.from_png16(bytes(png), request_id=png.request_id)
        except (ValueError, zlib.error) as e:
            raise GraspdError(
                200,
                "invalid_response",
                "The disparity map could not be decoded",
                str(e),
                png.request_id,
            ) from e

    def analyze(
        self,
        contacts: Sequence[ContactInput],
        mu: float,
        com: Sequence[float],
        rho: float | None = None,
        *,
        request_id: str | None = None,
        timeout: float | None = None,
        **fields: Any,
    ) -> AnalyzeResult:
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
        response = self._send(
            "POST",
            "/v1/analyze",
            content=json.dumps(body).encode(),
            content_type="application/json",
            accept=_JSON_ACCEPT,
            request_id=request_id,
            timeout=timeout,
        )
        return self._parse(response, AnalyzeResult.from_dict)

    # --- operations ---

    def healthz(self, *, request_id: str | None = None, timeout: float | None = None) -> Health:
        """``GET /healthz``: liveness and the admission counters."""
        response = self._send("GET", "/healthz", accept=_JSON_ACCEPT, request_id=request_id, timeout=timeout)
        return self._parse(response, Health.from_dict)

    def readyz(self, *, request_id: str | None = None, timeout: float | None = None) -> Health:
        """``GET /readyz``: the health while taking plans; raises ``shutting_down`` (503) once the
        server drains."""
        response = self._send("GET", "/readyz", accept=_JSON_ACCEPT, request_id=request_id, timeout=timeout)
        return self._parse(response, Health.from_dict)

    def metrics(self, *, request_id: str | None = None, timeout: float | None = None) -> str:
        """``GET /metrics``: the Prometheus text exposition."""
        response = self._send("GET", "/metrics", accept="text/plain", request_id=request_id, timeout=timeout)
        return response.text

    def openapi(self, *, request_id: str | None = None, timeout: float | None = None) -> dict[str, Any]:
        """``GET /openapi.json``: the served OpenAPI 3.1 document."""
        response = self._send(
            "GET", "/openapi.json", accept=_JSON_ACCEPT, request_id=request_id, timeout=timeout
        )
        try:
            doc = response.json()
        except ValueError as e:
            raise _invalid(response, f"the OpenAPI document is not JSON: {e}") from e
        if not isinstance(doc, dict):
            raise _invalid(response, "the OpenAPI document is not a JSON object")
        return doc

    # --- request building ---

    def _plan(
        self,
        parts: _ImageParts,
        multipart: bool,
        request_id: str | None,
        timeout: float | None,
        params: Mapping[str, Any],
        overlay: bool,
    ) -> httpx.Response:
        sent = _check_params(params)
        data = _read_image(parts.image, "image")
        # /v1/plan negotiates on Accept (the stereo endpoint only reads ?format=png).
        query: list[tuple[str, str]] = []
        accept = _PNG_ACCEPT if overlay else _JSON_ACCEPT
        if parts.mask is None and parts.background is None and not multipart:
            query.extend((name, _query_value(value)) for name, value in sent.items())
            return self._send(
                "POST",
                "/v1/plan",
                query=query,
                content=data,
                content_type=parts.content_type or sniff_media_type(data),
                accept=accept,
                request_id=request_id,
                timeout=timeout,
            )
        files: list[tuple[str, tuple[str | None, bytes, str]]] = [
            ("image", ("image", data, parts.content_type or sniff_media_type(data)))
        ]
        for name, value in (("mask", parts.mask), ("background", parts.background)):
            if value is not None:
                part = _read_image(value, name)
                files.append((name, (name, part, sniff_media_type(part))))
        self._add_params_part(files, sent)
        return self._send(
            "POST",
            "/v1/plan",
            query=query,
            files=files,
            accept=accept,
            request_id=request_id,
            timeout=timeout,
        )

    def _stereo(
        self,
        left: ImageInput,
        right: ImageInput,
        calibration: CalibrationInput,
        request_id: str | None,
        timeout: float | None,
        params: Mapping[str, Any],
        overlay: bool,
    ) -> httpx.Response:
        sent = _check_params(params)
        files = self._pair_parts(left, right)
        files.append(("calibration", (None, _read_calibration(calibration), "text/plain")))
        self._add_params_part(files, sent)
        return self._send(
            "POST",
            "/v1/plan/stereo",
            query=[("format", "png")] if overlay else [],
            files=files,
            accept=_PNG_ACCEPT if overlay else _JSON_ACCEPT,
            request_id=request_id,
            timeout=timeout,
        )

    def _rgbd(
        self,
        color: ImageInput,
        depth: ImageInput,
        camera: CameraInput,
        background: ImageInput | None,
        request_id: str | None,
        timeout: float | None,
        params: Mapping[str, Any],
        overlay: bool,
    ) -> httpx.Response:
        sent = _check_params(params)
        color_data = _read_image(color, "color")
        depth_data = _read_image(depth, "depth")
        files: list[tuple[str, tuple[str | None, bytes, str]]] = [
            ("color", ("color", color_data, sniff_media_type(color_data))),
            ("depth", ("depth", depth_data, sniff_media_type(depth_data))),
            ("camera", (None, _read_camera(camera), "application/json")),
        ]
        if background is not None:
            empty = _read_image(background, "background")
            files.append(("background", ("background", empty, sniff_media_type(empty))))
        self._add_params_part(files, sent)
        return self._send(
            "POST",
            "/v1/plan/rgbd",
            files=files,
            accept=_PNG_ACCEPT if overlay else _JSON_ACCEPT,
            request_id=request_id,
            timeout=timeout,
        )

    @staticmethod
    def _pair_parts(left: ImageInput, right: ImageInput) -> list[tuple[str, tuple[str | None, bytes, str]]]:
        left_data = _read_image(left, "left")
        right_data = _read_image(right, "right")
        return [
            ("left", ("left", left_data, sniff_media_type(left_data))),
            ("right", ("right", right_data, sniff_media_type(right_data))),
        ]

    @staticmethod
    def _add_params_part(
        files: list[tuple[str, tuple[str | None, bytes, str]]], params: Mapping[str, Any]
    ) -> None:
        if params:
            text = json.dumps({k: _json_value(v) for k, v in params.items()})
            files.append(("params", (None, text.encode(), "application/json")))

    # --- sending, retrying, answering ---

    def _send(
        self,
        method: str,
        path: str,
        *,
        query: Sequence[tuple[str, str]] = (),
        content: bytes | None = None,
        content_type: str | None = None,
        files: Sequence[tuple[str, tuple[str | None, bytes, str]]] | None = None,
        accept: str,
        request_id: str | None,
        timeout: float | None,
    ) -> httpx.Response:
        headers = {"Accept": accept}
        if content_type is not None:
            headers["Content-Type"] = content_type
        if request_id is not None:
            headers["X-Request-Id"] = request_id
        effective = self.timeout if timeout is None else timeout
        attempt = 0
        while True:
            # A fresh request each time: a multipart body is a stream, read once.
            request = self._http.build_request(
                method,
                path,
                params=list(query),
                content=content,
                files=files,
                headers=headers,
                timeout=effective,
            )
            try:
                response = self._http.send(request)
            except httpx.TimeoutException as e:
                if isinstance(e, httpx.ConnectTimeout) and attempt < self.retries:
                    self._sleep(self.backoff * 2**attempt)
                    attempt += 1
                    continue
                raise GraspdTransportError(
                    "timeout", f"{method} {path}: {type(e).__name__} after {effective} s: {e}", request_id
                ) from e
            except _RETRYABLE_TRANSPORT as e:
                if attempt < self.retries:
                    self._sleep(self.backoff * 2**attempt)
                    attempt += 1
                    continue
                raise GraspdTransportError(
                    "transport", f"{method} {self.base_url}{path}: {type(e).__name__}: {e}", request_id
                ) from e
            except httpx.HTTPError as e:
                raise GraspdTransportError(
                    "transport", f"{method} {self.base_url}{path}: {type(e).__name__}: {e}", request_id
                ) from e
            if response.status_code < 400:
                return response
            error = _error_from(response)
            if error.status == 503 and error.retry_after is not None and attempt < self.retries:
                self._sleep(error.retry_after)
                attempt += 1
                continue
            raise error

    def _sleep(self, seconds: float) -> None:
        time.sleep(min(max(0.0, seconds), self.max_retry_wait))

    @staticmethod
    def _parse(response: httpx.Response, build: Callable[[object, str | None], T]) -> T:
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

    @staticmethod
    def _png(response: httpx.Response) -> PngImage:
        if _media_type(response) != "image/png" or not response.content.startswith(PNG_SIGNATURE):
            raise _invalid(response, f"expected a PNG, got {_media_type(response) or 'no content type'}")
        try:
            return PngImage(response.content, request_id=response.headers.get("x-request-id"))
        except ValueError as e:
            raise _invalid(response, str(e)) from e


@dataclass(frozen=True)
class _ImageParts:
    """The pictures of one ``/v1/plan`` request: the image, and the optional mask and background."""

    image: ImageInput
    mask: ImageInput | None
    background: ImageInput | None
    #: The image's media type when the caller named it (else sniffed).
    content_type: str | None


def _contact_dict(contact: ContactInput) -> dict[str, Any]:
    if isinstance(contact, Contact):
        return contact.to_dict()
    if isinstance(contact, Mapping):
        return dict(contact)
    point, normal = contact
    return {"point": list(point), "inward_normal": list(normal)}
