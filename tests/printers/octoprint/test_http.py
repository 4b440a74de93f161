"""The transport against small local HTTP(S) servers: retries, messages, certificates."""

from __future__ import annotations

import http.server
import json
from pathlib import Path

import pytest

from printers.octoprint import Forbidden, Rejected, ServerSettings, Unreachable
from printers.octoprint.http import Transport, summary
from tests.helpers.http_servers import make_certificate, scripted, tls_context


def transport(server: http.server.HTTPServer, scheme: str = "http", **kw: object
              ) -> tuple[Transport, list[float]]:
    waits: list[float] = []
    settings = ServerSettings(f"{scheme}://127.0.0.1:{server.server_port}",
                              api_key="k-123", retries=3, backoff=0.5, **kw)
    return Transport(settings, sleep=waits.append), waits


def test_transient_statuses_are_retried_with_doubling_backoff():
    with scripted([(503, b""), (502, b""), (200, b'{"api": "0.1"}')]) as server:
        t, waits = transport(server)
        assert t.request("GET", "/api/version").json() == {"api": "0.1"}
    assert waits == [0.5, 1.0]
    assert [h["X-Api-Key"] for _, _, h in server.seen] == ["k-123"] * 3


@pytest.mark.parametrize(("status", "body", "error", "text"), [
    (403, b"Forbidden", Forbidden, "refused the API key (403"),
    (409, json.dumps({"error": "Printer is not operational"}).encode(), Rejected,
     "POST /api/files/local: 409 Conflict: Printer is not operational"),
    (413, b"<html><body>" + b"x" * 5000 + b"</body></html>", Rejected,
     "POST /api/files/local: 413 Request Entity Too Large"),
    (507, b"Insufficient storage: " + b"y" * 400, Rejected, "507"),
    (302, b"", Rejected, "302"),  # a redirect could take the key to another host
])
def test_errors_are_not_retried_and_read_in_one_short_line(status, body, error, text):
    with scripted([(status, body)]) as server:
        t, waits = transport(server)
        with pytest.raises(error) as err:
            t.request("POST", "/api/files/local", body=b"x")
    assert waits == [] and len(server.seen) == 1
    message = str(err.value)
    assert text in message and "\n" not in message and len(message) < 240
    assert "k-123" not in message


def test_a_refused_connection_is_retried_then_reported():
    with scripted([]) as server:
        port = server.server_port
    t = Transport(ServerSettings(f"http://127.0.0.1:{port}", retries=2, backoff=0.1),
                  sleep=(waits := []).append)
    with pytest.raises(Unreachable, match=r"connection refused .* \(3 attempts\)$"):
        t.request("GET", "/api/version")
    assert waits == [0.1, 0.2]


def test_summary_keeps_a_json_error_and_drops_html():
    assert summary(b'{"error": "Not enough space"}') == "Not enough space"
    assert summary(b"<!DOCTYPE html><p>500</p>") == ""
    assert summary(b"line one\nline two") == "line one line two"


@pytest.fixture(scope="module")
def certificate(tmp_path_factory) -> Path:
    return make_certificate(tmp_path_factory.mktemp("tls"))


def test_https_refuses_an_untrusted_certificate_and_trusts_a_given_one(certificate):
    with scripted([(200, b'{"server": "1"}')] * 2, context=tls_context(certificate)) as server:
        t, waits = transport(server, "https")
        with pytest.raises(Unreachable, match=r"certificate not trusted .* --cafile"):
            t.request("GET", "/api/version")
        assert waits == []  # a certificate does not get better by trying again
        trusting, _ = transport(server, "https", cafile=certificate / "server.pem")
        assert trusting.request("GET", "/api/version").json() == {"server": "1"}
