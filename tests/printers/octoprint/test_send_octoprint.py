"""``frepslice send`` against a real OctoPrint server and its virtual printer."""

from __future__ import annotations

import os
import pty
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from printers.octoprint import OctoPrint, ServerSettings
from slicer.cli.main import main
from tests.printers.octoprint.conftest import SLICE_ARGS
from tests.printers.octoprint.server import (
    API_KEY,
    MAX_UPLOAD,
    ROOT,
    free_port,
    start_server,
    stop_server,
)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """One OctoPrint for the module (it takes seconds to start)."""
    running = start_server(tmp_path_factory.mktemp("octoprint"))
    yield running
    stop_server(running)


def settings_file(folder: Path, url: str, key: str | None = API_KEY, **extra: object) -> Path:
    lines = [f'host = "{url}"', "poll_interval = 0.2", "backoff = 0.05"]
    lines += [f'api_key = "{key}"'] if key is not None else []
    lines += [f"{k} = {v!r}".replace("'", '"') for k, v in extra.items()]
    path = folder / f"octoprint-{len(list(folder.glob('octoprint-*.toml')))}.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    path.chmod(0o600)
    return path


def send(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["send", *args])
    out, err = capsys.readouterr()
    assert API_KEY not in out + err
    assert "Traceback" not in err
    return code, out, err


def client(server) -> OctoPrint:
    return OctoPrint(ServerSettings(server.url, api_key=API_KEY))


def test_a_model_is_sliced_in_memory_and_uploaded_byte_for_byte(server, work, capsys,
                                                                 monkeypatch):
    monkeypatch.setenv("FREPSLICE_API_KEY", API_KEY)
    code, out, err = send(capsys, str(work / "tiny.hf"), *SLICE_ARGS, "--host", server.url,
                        "--folder", "frepslice")
    assert code == 0, err
    assert f"{server.url}: uploaded frepslice/tiny.gcode" in out
    assert client(server).download("frepslice/tiny.gcode") == (work / "tiny.gcode").read_bytes()
    assert not list(work.glob("*.gcode.*")) and sorted(p.name for p in work.glob("*.gcode")) \
        == ["slow.gcode", "tiny.gcode"]  # nothing written beside the local slices
    assert server.job()["job"]["file"]["path"] != "frepslice/tiny.gcode"  # not selected


def test_print_and_watch_follow_the_job_to_completion(server, work, capsys):
    server.wait_until_idle()
    config = settings_file(work, server.url)
    code, out, err = send(capsys, str(work / "tiny.gcode"), "--config", str(config),
                          "--name", "watched.gcode", "--watch")
    assert code == 0, err
    assert "uploaded watched.gcode" in out and "printing" in out
    assert "watched.gcode: completed after" in out
    lines = err.splitlines()
    assert any(line.startswith("printing") and "layer " in line for line in lines), err
    layers = (work / "tiny.gcode").read_text().count("\n;LAYER:")
    assert layers > 10 and f"layer {layers}/{layers}" in err  # found from the file position
    assert "tool0 " in err and "bed " in err
    job = server.job()
    assert job["job"]["file"]["path"] == "watched.gcode"
    assert job["progress"]["completion"] == pytest.approx(100.0)
    assert job["state"] == "Operational"
    assert client(server).download("watched.gcode") == (work / "tiny.gcode").read_bytes()


def test_a_wrong_key_is_refused_in_one_line_and_nothing_is_uploaded(server, work, capsys):
    before = server.job()["job"]["file"]["path"]
    code, out, err = send(capsys, str(work / "tiny.gcode"), "--host", server.url,
                          "--api-key", "not-the-key", "--name", "wrongkey.gcode", "--print")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "refused the API key (403" in err
    assert not client(server).exists("wrongkey.gcode")
    assert server.job()["job"]["file"]["path"] == before


def test_an_upload_the_server_refuses_is_one_line_and_leaves_nothing(server, work, capsys):
    big = work / "big.gcode"
    big.write_bytes(b"G28\n" + b"; padding\n" * (MAX_UPLOAD // 10 + 1))
    code, out, err = send(capsys, str(big), "--host", server.url, "--api-key", API_KEY)
    assert code == 1 and out == ""
    assert err == "frepslice: error: POST /api/files/local: 400 Bad Request\n"
    assert not client(server).exists("big.gcode")


def test_a_stopped_server_is_retried_then_reported_in_one_line(work, capsys):
    url = f"http://127.0.0.1:{free_port()}"
    config = settings_file(work, url, retries=2)
    config.chmod(0o644)
    started = time.monotonic()
    code, out, err = send(capsys, str(work / "tiny.gcode"), "--config", str(config), "--print")
    assert code == 1 and out == ""
    assert err == (f"warning: {config} holds an API key that other users can read; "
                   f"chmod 600 {config}\n"
                   f"frepslice: error: cannot reach {url}: connection refused (is the "
                   f"server running?) (3 attempts)\n")
    config.chmod(0o600)
    assert send(capsys, str(work / "tiny.gcode"), "--config", str(config))[2].startswith(
        "frepslice: error: cannot reach")
    assert time.monotonic() - started >= 0.05 + 0.1  # backed off 0.05 s, then 0.1 s


def test_a_busy_printer_refuses_print_and_nothing_is_left_selected(server, work, capsys):
    server.wait_until_idle()
    api = client(server)
    # Dwells ahead of the part keep the virtual printer busy long enough to pause it.
    dwells = b"G4 P500\n" * 120
    busy = api.upload("busy.gcode", dwells + (work / "tiny.gcode").read_bytes(), start=True)
    assert busy.printing
    status, _ = server.api("POST", "/api/job", {"command": "pause", "action": "pause"})
    assert status == 204
    try:
        # OctoPrint pauses asynchronously (Pausing, then Paused): wait for it to settle,
        # which took over 30 s once on a loaded machine.
        deadline = time.monotonic() + 90
        while server.job()["state"] != "Paused":
            assert time.monotonic() < deadline, server.job()["state"]
            time.sleep(0.1)
        code, out, err = send(capsys, str(work / "tiny.gcode"), "--host", server.url,
                              "--api-key", API_KEY, "--name", "second.gcode", "--print")
        assert code == 1 and out == ""
        assert err.count("\n") == 1
        assert "the printer is busy (paus" in err and "busy.gcode): nothing was uploaded" in err
        assert not api.exists("second.gcode")
        assert server.job()["job"]["file"]["path"] == "busy.gcode"
    finally:
        server.api("POST", "/api/job", {"command": "cancel"})
        server.wait_until_idle()


def interruptible() -> None:
    """Ctrl-C's default in the child: a suite started in the background (where the shell
    ignores SIGINT, and children inherit that) must still see the command handle it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_without_a_terminal_stops_watching_and_leaves_the_job(server, work):
    server.wait_until_idle()
    config = settings_file(work, server.url)
    proc = subprocess.Popen(
        [sys.executable, "-m", "slicer", "send", str(work / "slow.gcode"), "--config",
         str(config), "--name", "interrupted.gcode", "--watch"],
        cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, preexec_fn=interruptible)
    try:
        assert "uploaded interrupted.gcode" in proc.stdout.readline()
        first = proc.stderr.readline()  # a status line: it is watching
        assert first.startswith(("printing", "operational", "starting")), first
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 130
        assert ("stopped watching (no terminal to ask whether to cancel); interrupted.gcode "
                "goes on printing on the server") in err
        assert API_KEY not in out + err + first
        job = server.job()
        assert job["job"]["file"]["path"] == "interrupted.gcode"
        assert job["state"] in ("Printing", "Finishing", "Operational")
        assert job["state"] != "Operational" or job["progress"]["completion"] == 100
    finally:
        proc.kill()
        server.api("POST", "/api/job", {"command": "cancel"})  # no need to print it all
        server.wait_until_idle()


def test_a_job_cancelled_on_the_server_ends_the_watch_with_an_error(server, work):
    server.wait_until_idle()
    config = settings_file(work, server.url)
    proc = subprocess.Popen(
        [sys.executable, "-m", "slicer", "send", str(work / "slow.gcode"), "--config",
         str(config), "--name", "elsewhere.gcode", "--watch"],
        cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        assert "uploaded elsewhere.gcode" in proc.stdout.readline()
        proc.stderr.readline()  # watching
        assert server.api("POST", "/api/job", {"command": "cancel"})[0] == 204
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 1
        assert err.splitlines()[-1].startswith("frepslice: error: elsewhere.gcode: cancelled")
        assert "completed" not in out
    finally:
        proc.kill()
        server.wait_until_idle()


def test_a_printer_error_ends_the_watch_as_failed(server, work):
    server.wait_until_idle()
    config = settings_file(work, server.url)
    proc = subprocess.Popen(
        [sys.executable, "-m", "slicer", "send", str(work / "slow.gcode"), "--config",
         str(config), "--name", "halted.gcode", "--watch"],
        cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        assert "uploaded halted.gcode" in proc.stdout.readline()
        proc.stderr.readline()  # watching
        status, _ = server.api("POST", "/api/printer/command",
                               {"commands": ["!!DEBUG:trigger_fatal_error_marlin"]})
        assert status == 204
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 1
        last = err.splitlines()[-1]
        assert last.startswith("frepslice: error: halted.gcode: failed"), err
        assert "completed" not in out
    finally:
        proc.kill()
        server.api("POST", "/api/connection", {"command": "connect", "port": "VIRTUAL",
                                               "autoconnect": True})
        server.wait_until_idle()


def test_ctrl_c_on_a_terminal_asks_and_cancels_the_job_on_the_server(server, work):
    server.wait_until_idle()
    config = settings_file(work, server.url)
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-m", "slicer", "send", str(work / "slow.gcode"), "--config",
         str(config), "--name", "asked.gcode", "--watch"],
        cwd=ROOT, stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        preexec_fn=interruptible)
    os.close(slave)
    try:
        assert b"uploaded asked.gcode" in proc.stdout.readline()
        proc.stderr.readline()  # watching
        proc.send_signal(signal.SIGINT)
        assert proc.stdout.read(len(PROMPT)) == PROMPT
        os.write(master, b"y\n")
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 130
        assert b"frepslice: cancelled asked.gcode on the server" in err
        assert API_KEY.encode() not in out + err
        server.wait_until_idle()
        job = server.job()
        assert job["job"]["file"]["path"] == "asked.gcode"
        assert job["progress"]["completion"] is None or job["progress"]["completion"] < 100
    finally:
        proc.kill()
        os.close(master)
        server.wait_until_idle()


#: What Ctrl-C asks on a terminal.
PROMPT = b"cancel asked.gcode on the server? [y/N] "


def test_a_printer_that_is_not_connected_refuses_print(server, work, capsys):
    server.wait_until_idle()
    assert server.api("POST", "/api/connection", {"command": "disconnect"})[0] == 204
    try:
        code, out, err = send(capsys, str(work / "tiny.gcode"), "--host", server.url,
                              "--api-key", API_KEY, "--name", "offline.gcode", "--watch")
        assert code == 1 and out == ""
        assert err.startswith("frepslice: error: the printer is not operational (")
        assert err.count("\n") == 1 and "nothing was uploaded" in err
        assert not client(server).exists("offline.gcode")
    finally:
        server.api("POST", "/api/connection", {"command": "connect", "port": "VIRTUAL",
                                               "autoconnect": True})
        server.wait_until_idle()


def test_the_key_is_in_no_log_and_no_uploaded_file(server, work):
    api = client(server)
    for path in ("frepslice/tiny.gcode", "watched.gcode"):
        assert API_KEY.encode() not in api.download(path)
    assert server.logs() and API_KEY not in server.logs()
