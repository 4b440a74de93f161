"""Small local HTTP(S) servers that answer from a script, and a self-signed certificate."""

from __future__ import annotations

import http.server
import shutil
import ssl
import subprocess
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

__all__ = ["Scripted", "make_certificate", "scripted", "tls_context"]


class Scripted(http.server.BaseHTTPRequestHandler):
    """Answers each request with the next (status, body) of the server's script and
    records (method, path, headers) in ``server.seen``."""

    def do_GET(self) -> None:
        self.server.seen.append((self.command, self.path, dict(self.headers)))
        # Read the body first: answering a large upload unread resets the connection.
        self.rfile.read(int(self.headers.get("Content-Length") or 0))
        status, body = self.server.script.pop(0) if self.server.script else (200, b"{}")
        self.send_response(status)
        if status in (301, 302):
            self.send_header("Location", "http://127.0.0.2:9/elsewhere")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    do_POST = do_DELETE = do_GET

    def log_message(self, *args: object) -> None:
        pass  # quiet


@contextmanager
def scripted(script: list[tuple[int, bytes]], context: ssl.SSLContext | None = None,
             handler: type[Scripted] = Scripted) -> Iterator[http.server.HTTPServer]:
    """Serve ``script`` on 127.0.0.1 (TLS with ``context``) while the block runs."""
    server = http.server.HTTPServer(("127.0.0.1", 0), handler)
    server.script, server.seen = list(script), []
    if context is not None:
        server.socket = context.wrap_socket(server.socket, server_side=True)
    thread = threading.Thread(target=server.serve_forever, args=(0.02,), daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.shutdown()
        server.server_close()


def make_certificate(folder: Path) -> Path:
    """Write a self-signed certificate for 127.0.0.1 (``server.pem``) and its key
    (``key.pem``) into ``folder``; skips the test without the openssl command."""
    if shutil.which("openssl") is None:
        pytest.skip("needs the openssl command to make a certificate")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                    "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                    "-keyout", str(folder / "key.pem"), "-out", str(folder / "server.pem")],
                   check=True, capture_output=True)
    return folder


def tls_context(folder: Path) -> ssl.SSLContext:
    """A server context with the certificate of :func:`make_certificate`."""
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(folder / "server.pem", folder / "key.pem")
    return context
