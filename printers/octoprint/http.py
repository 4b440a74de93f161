"""HTTP transport to the print server, on the standard library's ``urllib``.

The API key goes in a header, certificates are verified, and transient failures are tried
again with backoff.
"""

from __future__ import annotations

import http.client
import json
import socket
import ssl
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from printers.octoprint.errors import Forbidden, NotFound, Rejected, Unreachable
from printers.octoprint.settings import ServerSettings

__all__ = ["Response", "Transport", "summary"]

#: Statuses of a proxy or a server that is starting or overloaded: worth another try.
TRANSIENT_STATUS = (502, 503, 504)
#: The most characters of a server's error body repeated in a message.
BODY_CHARS = 160


@dataclass(frozen=True)
class Response:
    """A server's reply with a 2xx status."""

    status: int
    body: bytes

    def json(self) -> Any:
        """The body parsed as JSON (``None`` when empty or not JSON)."""
        try:
            return json.loads(self.body) if self.body else None
        except ValueError:
            return None


class Transport:
    """Requests to one server, with its settings.

    Parameters
    ----------
    settings : ServerSettings
    sleep : Callable[[float], None]
        Waits between retries (tests pass a recorder).
    """

    def __init__(self, settings: ServerSettings,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.settings = settings
        self._sleep = sleep
        context = None
        if urllib.parse.urlsplit(settings.url).scheme == "https":
            # Verification stays on: a given certificate is trusted besides the system's.
            context = ssl.create_default_context()
            if settings.cafile is not None:
                context.load_verify_locations(cafile=str(settings.cafile))
        self._opener = urllib.request.build_opener(
            urllib.request.HTTPSHandler(context=context), _NoRedirect())

    def url(self, path: str) -> str:
        """The address of ``path`` (``/api/...``) on the server, with its name quoted."""
        return self.settings.url + urllib.parse.quote(path)

    def request(self, method: str, path: str, *, body: bytes | None = None,
                content_type: str | None = None, payload: Any = None,
                retry_sent: bool = True) -> Response:
        """Send one request; return its 2xx reply.

        Parameters
        ----------
        method, path : str
            E.g. ``"GET"``, ``"/api/job"``.
        body, content_type
            A raw body; or ``payload``, sent as JSON.
        retry_sent : bool
            Whether to try again after a failure that may have reached the server (a
            reset, a timeout, a 502-504). Refused connections and unknown names are
            always tried again: the server never saw those.

        Raises
        ------
        Unreachable
            When every attempt failed on the network.
        Forbidden, NotFound, Rejected
            On a 4xx or other error status, at once (4xx are never retried).
        """
        if payload is not None:
            body, content_type = json.dumps(payload).encode(), "application/json"
        headers = {"X-Api-Key": self.settings.api_key, "Accept": "application/json"}
        if not self.settings.api_key:
            del headers["X-Api-Key"]
        if content_type:
            headers["Content-Type"] = content_type
        attempts = self.settings.retries + 1
        reached = False
        for attempt in range(attempts):
            if attempt:
                self._sleep(self.settings.backoff * 2 ** (attempt - 1))
            req = urllib.request.Request(self.url(path), data=body, headers=headers,
                                         method=method)
            try:
                with self._opener.open(req, timeout=self.settings.timeout) as reply:
                    return Response(reply.status, reply.read())
            except urllib.error.HTTPError as exc:
                error = _status_error(method, path, exc)
                if exc.code not in TRANSIENT_STATUS or not retry_sent:
                    raise error from None
                failure, reached = str(error), True
            except (urllib.error.URLError, OSError, http.client.HTTPException) as exc:
                failure, unsent = _network_reason(exc)
                reached = reached or not unsent
                if _is_certificate(exc):
                    raise Unreachable(f"{self.settings.url}: {failure}", reached) from None
                if not (unsent or retry_sent):
                    raise Unreachable(f"{self.settings.url}: {failure}", reached) from None
        tries = f" ({attempts} attempts)" if attempts > 1 else ""
        raise Unreachable(f"cannot reach {self.settings.url}: {failure}{tries}", reached)


class _NoRedirect(urllib.request.HTTPRedirectHandler):
    """Redirects are refused: urllib would follow one to another host with the key."""

    def redirect_request(self, req, fp, code, msg, headers, newurl):  # type: ignore[override]
        return None


def _status_error(method: str, path: str, exc: urllib.error.HTTPError) -> Rejected:
    try:
        body = exc.read() if exc.fp is not None else b""
    except (OSError, http.client.HTTPException):  # e.g. a 413 sent before hanging up
        body = b""
    text = summary(body)
    what = f"{method} {path}: {exc.code} {exc.reason}" + (f": {text}" if text else "")
    if exc.code in (401, 403):
        return Forbidden(f"the server refused the API key ({exc.code} {exc.reason}): check "
                         "--api-key, FREPSLICE_API_KEY or api_key in the settings file",
                         exc.code)
    if exc.code == 404:
        return NotFound(what, exc.code)
    return Rejected(what, exc.code)


def summary(body: bytes) -> str:
    """A server's error body in one short line: JSON ``error`` or the text, HTML dropped."""
    text = body.decode("utf-8", "replace").strip()
    try:
        data = json.loads(text)
        if isinstance(data, dict) and isinstance(data.get("error"), str):
            text = data["error"]
    except ValueError:
        if text.lstrip().startswith("<"):  # an HTML error page says nothing more
            return ""
    text = " ".join(text.split())
    return text if len(text) <= BODY_CHARS else text[:BODY_CHARS - 3] + "..."


def _network_reason(exc: BaseException) -> tuple[str, bool]:
    """A short reason for a network failure, and whether the request surely never
    reached the server."""
    reason: BaseException | str = exc.reason if isinstance(exc, urllib.error.URLError) else exc
    if isinstance(reason, ConnectionRefusedError):
        return "connection refused (is the server running?)", True
    if isinstance(reason, socket.gaierror):
        return f"unknown host name ({reason.strerror})", True
    if isinstance(reason, TimeoutError | socket.timeout):
        return "timed out", False
    if isinstance(reason, ssl.SSLCertVerificationError):
        return (f"certificate not trusted ({reason.verify_message}); give the server's "
                "certificate with --cafile or cafile in the settings file"), False
    if isinstance(reason, ConnectionResetError | http.client.RemoteDisconnected):
        return "the connection was closed by the server", False
    text = getattr(reason, "strerror", None) or str(reason) or type(reason).__name__
    return text, False


def _is_certificate(exc: BaseException) -> bool:
    reason = exc.reason if isinstance(exc, urllib.error.URLError) else exc
    return isinstance(reason, ssl.SSLError)
