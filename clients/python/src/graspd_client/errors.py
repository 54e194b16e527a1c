"""The exceptions of the client: one hierarchy, so callers catch by kind.

::

    GraspdError                      everything below (status, code, title, detail, request_id,
    |                                retry_after, problem)
    +-- GraspdTransportError         no HTTP answer (status None); __cause__ is the httpx exception
    |   +-- GraspdConnectionError    code "transport": refused, reset, DNS, protocol errors
    |   +-- GraspdTimeoutError       code "timeout": connect, read, write or pool timeout
    +-- GraspdStatusError            an HTTP error answer; the generic class for statuses not below
    |   +-- BadRequestError              400  (empty_image, malformed_json, ...)
    |   +-- UnauthorizedError            401  (unauthorized: no key or a wrong one)
    |   +-- NotFoundError                404
    |   +-- RequestTimeoutError          408  (the body did not arrive in time)
    |   +-- PayloadTooLargeError         413  (body_too_large)
    |   +-- UnsupportedMediaTypeError    415  (unsupported_media_type, content_type_mismatch)
    |   +-- UnprocessableEntityError     422  (invalid_parameter, undecodable_image, ...)
    |   +-- ServiceUnavailableError      503  (overloaded with retry_after, plan_timeout, ...)
    +-- GraspdResponseError          code "invalid_response": a success that breaks the contract

* Every ``application/problem+json`` answer (RFC 9457) becomes the :class:`GraspdStatusError`
  subclass of its status with the server's ``status``, ``code``, ``title``, ``detail`` and
  ``request_id``, the whole body in ``problem``, and ``retry_after`` (seconds) when the server sent
  ``Retry-After``. An error status without a problem body (e.g. from a proxy) has code
  ``http_error`` and an empty ``problem``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


class GraspdError(Exception):
    """An error answer of the graspd service, or a failure to get one."""

    def __init__(
        self,
        status: int | None,
        code: str,
        title: str,
        detail: str,
        request_id: str | None = None,
        retry_after: float | None = None,
        problem: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(status, code, title, detail, request_id, retry_after, problem)
        #: The HTTP status; None when no answer was received (transport errors).
        self.status = status
        #: The stable machine-readable code (the README's error table, or a client code above).
        self.code = code
        #: A short summary that is the same for every occurrence of this code.
        self.title = title
        #: What exactly was wrong with this request.
        self.detail = detail
        #: The request id (the ``request_id`` of the body, else the ``X-Request-Id`` header).
        self.request_id = request_id
        #: Seconds from ``Retry-After`` (503 ``overloaded``), else None.
        self.retry_after = retry_after
        #: The whole problem+json body, extension members included; empty for client codes.
        self.problem: Mapping[str, Any] = dict(problem or {})

    def __str__(self) -> str:
        where = f" (request {self.request_id})" if self.request_id else ""
        status = f"{self.status} " if self.status is not None else ""
        return f"{status}{self.code}: {self.detail}{where}"

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(status={self.status!r}, code={self.code!r}, "
            f"detail={self.detail!r}, request_id={self.request_id!r}, retry_after={self.retry_after!r})"
        )


class GraspdTransportError(GraspdError):
    """No HTTP answer: the connection failed or a timeout expired. ``status`` is None, ``code`` is
    ``timeout`` or ``transport``; ``__cause__`` is the underlying httpx exception. Raised as one of
    its two subclasses; catch it to handle both."""

    def __init__(self, code: str, detail: str, request_id: str | None = None) -> None:
        title = "The request timed out" if code == "timeout" else "The server could not be reached"
        super().__init__(None, code, title, detail, request_id)
        # Exception pickles its args; keep them the ones this __init__ takes.
        self.args = (code, detail, request_id)


class GraspdConnectionError(GraspdTransportError):
    """Code ``transport``: connection refused or reset, a name that does not resolve, a connection
    closed without an answer, a protocol error (retried with backoff first, up to ``retries``)."""


class GraspdTimeoutError(GraspdTransportError):
    """Code ``timeout``: a client-side timeout (connect timeouts are retried first, read and write
    timeouts are not: the server may still be planning)."""


class GraspdStatusError(GraspdError):
    """An HTTP error answer (``status`` is set). Raised as the subclass of its status when there is
    one, else as this class itself (e.g. a 500, or a 502 from a proxy)."""


class BadRequestError(GraspdStatusError):
    """400: the body could not be read as the request (``empty_image``, ``malformed_json``, ...)."""


class UnauthorizedError(GraspdStatusError):
    """401 ``unauthorized``: the server has API keys and the request had none or a wrong one."""


class NotFoundError(GraspdStatusError):
    """404: no such route (an old server, or a base URL with a wrong path)."""


class RequestTimeoutError(GraspdStatusError):
    """408: the server gave up waiting for the request's body."""


class PayloadTooLargeError(GraspdStatusError):
    """413 ``body_too_large``: the body is over the server's ``GRASPD_MAX_BODY_BYTES``."""


class UnsupportedMediaTypeError(GraspdStatusError):
    """415: a content type the endpoint does not take, or one the bytes contradict."""


class UnprocessableEntityError(GraspdStatusError):
    """422: well-formed but refused (``invalid_parameter``, ``unknown_parameter``,
    ``undecodable_image``, size mismatches, invalid calibrations or cameras, ...)."""


class ServiceUnavailableError(GraspdStatusError):
    """503: ``overloaded`` (shed before any work; ``retry_after`` set and retried by the client),
    ``plan_timeout`` (over the server's time limit; not retried), ``shutting_down``."""


#: The class of each status that has its own.
STATUS_ERRORS: Mapping[int, type[GraspdStatusError]] = {
    400: BadRequestError,
    401: UnauthorizedError,
    404: NotFoundError,
    408: RequestTimeoutError,
    413: PayloadTooLargeError,
    415: UnsupportedMediaTypeError,
    422: UnprocessableEntityError,
    503: ServiceUnavailableError,
}


class GraspdResponseError(GraspdError):
    """Code ``invalid_response``: an answer that does not follow the service's contract (a success
    whose body does not fit its schema, a PNG that is not one)."""


def status_class(status: int) -> type[GraspdStatusError]:
    """The class of an HTTP error answer of this status."""
    return STATUS_ERRORS.get(status, GraspdStatusError)


def transport_error(code: str, detail: str, request_id: str | None = None) -> GraspdTransportError:
    """The error of a request that got no answer: ``timeout`` or ``transport``."""
    cls = GraspdTimeoutError if code == "timeout" else GraspdConnectionError
    return cls(code, detail, request_id)
