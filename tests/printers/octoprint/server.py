"""Real print servers for the tests: their cached venvs, and a configured OctoPrint.

OctoPrint starts without its wizard, with one user's API key and its virtual printer at
full speed.
"""

from __future__ import annotations

import http.client
import json
import os
import socket
import subprocess
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / ".ci" / "server-venv"
#: The API key of the tests' user; no output, log or upload may contain it.
API_KEY = "frepTestKey7f3c9a1e5b2d4086aa17"
#: The largest upload the server takes, in bytes (its default is 1 GB).
MAX_UPLOAD = 1_000_000
#: Seconds the server may take to start and connect its virtual printer.
START_TIMEOUT = 90.0


def server_venv(name: str) -> Path:
    """The venv of a print server (``octoprint``, ``moonraker``); made by the script in CI
    (a failure is an error there), skipped with the reason elsewhere when it is missing."""
    check = subprocess.run(["bash", str(SCRIPT), name, "--check"], capture_output=True,
                           text=True)
    if check.returncode == 0:
        return Path(check.stdout.strip())
    if os.environ.get("CI", "").lower() not in ("1", "true", "yes"):
        pytest.skip(f"no {name} venv: run 'bash {SCRIPT.relative_to(ROOT)} {name}' once "
                    "(minutes) to test sending to it")
    made = subprocess.run(["bash", str(SCRIPT), name], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.fail(f"could not install {name} for the tests:\n{made.stderr[-2000:]}")
    return Path(made.stdout.strip())


def free_port() -> int:
    """A TCP port nothing listens on (now)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def write_basedir(base: Path, port: int) -> None:
    """config.yaml and users.yaml (JSON is YAML) of a server that needs no first-run
    set-up: access control on, one admin with :data:`API_KEY`, the virtual printer
    connected at start, without delays, already hot (so M109/M190 do not wait); uploads
    above :data:`MAX_UPLOAD` bytes are refused."""
    config = {
        "server": {"host": "127.0.0.1", "port": port, "firstRun": False,
                   "uploads": {"maxSize": MAX_UPLOAD},
                   "onlineCheck": {"enabled": False}, "pluginBlacklist": {"enabled": False}},
        "serial": {"port": "VIRTUAL", "baudrate": 0, "autoconnect": True},
        "plugins": {
            "_disabled": ["discovery", "softwareupdate", "announcements", "tracking",
                          "errortracking", "achievements", "backup", "pluginmanager",
                          "health_check", "firmware_check", "file_check", "pi_support"],
            "virtual_printer": {"enabled": True, "throttle": 0, "waitInterval": 0.1,
                                "ambientTemperature": 215.0, "simulateReset": False,
                                "sendBusy": False},
        },
    }
    # A password hash no password matches: the tests use only the API key.
    users = {"_version": 2, "tester": {"password": "!", "active": True,
                                       "groups": ["admins", "users"], "permissions": [],
                                       "apikey": API_KEY, "settings": {}}}
    base.mkdir(parents=True, exist_ok=True)
    (base / "config.yaml").write_text(json.dumps(config), encoding="utf-8")
    (base / "users.yaml").write_text(json.dumps(users), encoding="utf-8")


@dataclass
class Server:
    """A running OctoPrint: its address, basedir and process."""

    url: str
    base: Path
    process: subprocess.Popen

    def api(self, method: str, path: str, payload: Any = None) -> tuple[int, Any]:
        """A request straight through urllib (not the client under test): status, body
        (JSON when it is)."""
        body = json.dumps(payload).encode() if payload is not None else None
        req = urllib.request.Request(self.url + path, data=body, method=method,
                                     headers={"X-Api-Key": API_KEY,
                                              "Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=30) as reply:
                status, raw = reply.status, reply.read()
        except urllib.error.HTTPError as exc:
            status, raw = exc.code, exc.read()
        try:
            return status, json.loads(raw) if raw else None
        except ValueError:
            return status, raw

    def job(self) -> dict:
        """``/api/job`` as the server says it."""
        return self.api("GET", "/api/job")[1]

    def wait_until_idle(self, timeout: float = 30.0) -> None:
        """Wait for the printer to be operational and not printing."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            status, data = self.api("GET", "/api/printer")
            flags = (data or {}).get("state", {}).get("flags", {}) if status == 200 else {}
            if flags.get("operational") and not any(
                    flags.get(k) for k in ("printing", "paused", "pausing", "cancelling",
                                           "finishing")):
                return
            time.sleep(0.1)
        raise AssertionError(f"the printer did not become idle: {self.log_tail()}")

    def logs(self) -> str:
        """Everything the server logged."""
        return "\n".join(p.read_text(errors="replace")
                         for p in sorted(self.base.rglob("*.log")))

    def log_tail(self) -> str:
        return self.logs()[-3000:]


def start_server(base: Path) -> Server:
    """Start OctoPrint on 127.0.0.1 with a fresh ``base`` and wait for its printer."""
    venv = server_venv("octoprint")
    port = free_port()
    write_basedir(base, port)
    with (base / "serve.log").open("wb") as out:  # the server keeps its own descriptor
        # The server refuses to run as root (as CI does) unless told.
        process = subprocess.Popen(
            [str(venv / "bin" / "octoprint"), "--basedir", str(base), "serve",
             "--iknowwhatimdoing", "--host", "127.0.0.1", "--port", str(port)],
            stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    server = Server(f"http://127.0.0.1:{port}", base, process)
    try:
        _wait_until_operational(server)
    except BaseException:  # a server that never came up is not left running
        stop_server(server)
        raise
    return server


def _wait_until_operational(server: Server) -> None:
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        if server.process.poll() is not None:
            raise AssertionError(f"OctoPrint exited: {server.log_tail()}")
        try:
            status, data = server.api("GET", "/api/connection")
        except (OSError, http.client.HTTPException):  # still starting
            status, data = 0, None
        if status == 200 and data["current"]["state"] == "Operational":
            return
        time.sleep(0.25)
    raise AssertionError(f"OctoPrint did not start in {START_TIMEOUT:g} s: "
                         f"{server.log_tail()}")


def stop_server(server: Server) -> None:
    """Stop the server's process."""
    server.process.terminate()
    try:
        server.process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        server.process.kill()
        server.process.wait()
