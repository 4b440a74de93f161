"""``frepslice send`` to a real Moonraker through its ``[octoprint_compat]`` API.

No Klipper runs behind it, so its printer is offline: uploads work, prints are refused.
"""

from __future__ import annotations

import http.client
import json
import subprocess
import time
import urllib.request

import pytest

from slicer.cli.main import main
from tests.printers.octoprint.conftest import SLICE_ARGS
from tests.printers.octoprint.server import free_port, server_venv

CONFIG = """[server]
host: 127.0.0.1
port: {port}
klippy_uds_address: {data}/klippy.sock

[machine]
provider: none
validate_service: False

[authorization]
trusted_clients:
    127.0.0.0/8

[octoprint_compat]
"""


@pytest.fixture(scope="module")
def moonraker(tmp_path_factory):
    """A Moonraker on 127.0.0.1: its address, data folder, API key and log file."""
    venv = server_venv("moonraker")
    data = tmp_path_factory.mktemp("moonraker")
    port = free_port()
    conf = data / "moonraker.conf"
    conf.write_text(CONFIG.format(port=port, data=data), encoding="utf-8")
    log = data / "moonraker.log"
    proc = subprocess.Popen([str(venv / "bin" / "moonraker"), "-d", str(data), "-c", str(conf),
                             "-l", str(log)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, log.read_text(errors="replace")[-3000:]
            assert time.monotonic() < deadline, "Moonraker did not start in 60 s"
            try:
                with urllib.request.urlopen(url + "/access/api_key", timeout=5) as reply:
                    key = json.load(reply)["result"]  # asked as a trusted client
                break
            except (OSError, http.client.HTTPException):  # still starting
                time.sleep(0.2)
        yield url, data, key, log
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def send(capsys, key: str, *args: str) -> tuple[int, str, str]:
    code = main(["send", *args])
    out, err = capsys.readouterr()
    assert key not in out + err and "Traceback" not in err
    return code, out, err


def test_an_upload_lands_byte_for_byte_in_its_gcode_folder(moonraker, work, capsys,
                                                           monkeypatch):
    url, data, key, log = moonraker
    monkeypatch.setenv("FREPSLICE_API_KEY", key)
    code, out, err = send(capsys, key, str(work / "tiny.hf"), *SLICE_ARGS, "--host", url,
                          "--folder", "frepslice")
    assert code == 0, err
    assert f"{url}: uploaded frepslice/tiny.gcode" in out
    stored = data / "gcodes" / "frepslice" / "tiny.gcode"
    assert stored.read_bytes() == (work / "tiny.gcode").read_bytes()
    assert key not in log.read_text(errors="replace")


def test_a_print_without_klipper_is_refused_in_one_line(moonraker, work, capsys,
                                                        monkeypatch):
    url, data, key, _ = moonraker
    monkeypatch.setenv("FREPSLICE_API_KEY", key)
    code, out, err = send(capsys, key, str(work / "tiny.gcode"), "--host", url,
                          "--name", "offline.gcode", "--print")
    assert code == 1 and out == ""
    assert err == ("frepslice: error: the printer is not operational (Offline): nothing was "
                   "uploaded; connect it on the server first\n")
    assert not (data / "gcodes" / "offline.gcode").exists()


def test_a_wrong_key_is_refused_even_from_a_trusted_address(moonraker, work, capsys):
    url, data, key, _ = moonraker
    code, out, err = send(capsys, key, str(work / "tiny.gcode"), "--host", url,
                          "--api-key", "wrong", "--name", "wrongkey.gcode")
    assert code == 1 and out == ""
    assert err.startswith("frepslice: error: the server refused the API key (401")
    assert not (data / "gcodes" / "wrongkey.gcode").exists()
