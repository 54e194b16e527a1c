"""One exception type for everything that can go wrong talking to graspd.

* Every ``application/problem+json`` answer (RFC 9457) becomes :class:`GraspdError` with the
  server's ``status``, ``code``, ``title``, ``detail`` and ``request_id``, and ``retry_after``
  (seconds) when the server sent ``Retry-After``.
* A failure to talk to the server at all becomes :class:`GraspdTransportError` (a subclass, so one
  ``except GraspdError`` catches both) with ``status = None`` and code ``timeout`` (connect, read,
  write or pool timeout) or ``transport`` (connection refused, reset, DNS, protocol errors).
* Answers that are not what the contract promises: ``http_error`` (an error status without a
  problem body, e.g. from a proxy) and ``invalid_response`` (a success whose body does not fit its
  schema).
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
    ``timeout`` or ``transport``; ``__cause__`` is the underlying httpx exception."""

    def __init__(self, code: str, detail: str, request_id: str | None = None) -> None:
        title = "The request timed out" if code == "timeout" else "The server could not be reached"
        super().__init__(None, code, title, detail, request_id)
        # Exception pickles its args; keep them the ones this __init__ takes.
        self.args = (code, detail, request_id)
