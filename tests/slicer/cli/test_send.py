"""``frepslice send`` without a print server: settings errors, inputs, and HTTPS.

The HTTPS case talks to a local TLS server that answers as OctoPrint does.
"""

from __future__ import annotations

import json

import pytest

from slicer.cli.main import main
from tests.helpers.http_servers import make_certificate, scripted, tls_context

UPLOADED = json.dumps({"done": True, "files": {"local": {"name": "part.gcode",
                                                         "path": "part.gcode"}}}).encode()


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.delenv("FREPSLICE_API_KEY", raising=False)


@pytest.fixture
def part(tmp_path):
    path = tmp_path / "part.gcode"
    path.write_text("G28\nG1 X10 Y10\n", encoding="ascii")
    return path


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["send", *args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


@pytest.mark.parametrize(("settings", "args", "message"), [
    ("", [], "no print server: give --host URL"),
    ('host = "http://pi"\nretries = 99\n', [], "octoprint.toml: retries: expected 0 to 10"),
    ('host = "http://pi"\napikey = "x"\n', [], "octoprint.toml: unknown key 'apikey'"),
    ("", ["--host", "pi.local"], "command line: host: expected an http:// or https://"),
    ("", ["--host", "http://pi", "--cafile", "missing.pem"], "cafile: no such file"),
])
def test_bad_settings_are_one_line_errors(tmp_path, capsys, part, settings, args, message):
    if settings:
        (tmp_path / "config" / "frepslice").mkdir(parents=True)
        (tmp_path / "config" / "frepslice" / "octoprint.toml").write_text(settings)
    code, out, err = run(capsys, str(part), *args)
    assert code == 1 and out == ""
    assert err.startswith("frepslice: error: ") and message in err and err.count("\n") == 1


def test_inputs_that_cannot_be_sent_are_one_line_errors(tmp_path, capsys):
    code, _, err = run(capsys, str(tmp_path / "missing.gcode"), "--host", "http://pi")
    assert code == 1 and "missing.gcode" in err and err.count("\n") == 1
    code, _, err = run(capsys, "gallery:sphere", "-p", "sls-generic", "--host", "http://pi")
    assert code == 1 and "print servers take G-code" in err and err.count("\n") == 1


def test_a_name_that_cannot_be_sent_is_refused_before_uploading(capsys, part):
    with scripted([(200, b'{"api": "0.1"}'), (404, b"")]) as server:
        code, out, err = run(capsys, str(part), "--host", f"http://127.0.0.1:"
                             f"{server.server_port}", "--name", 'a"b.gcode')
    assert code == 1 and out == ""
    assert err.startswith("frepslice: error: cannot send 'a\"b.gcode' in a form")
    assert "POST" not in [m for m, _, _ in server.seen]


def test_https_needs_the_servers_certificate_given(tmp_path, capsys, part):
    certificate = make_certificate(tmp_path)
    answers = [(200, b'{"api": "0.1"}'), (404, b""), (201, UPLOADED)]
    with scripted(list(answers), context=tls_context(certificate)) as server:
        url = f"https://127.0.0.1:{server.server_port}"
        code, out, err = run(capsys, str(part), "--host", url, "--api-key", "k-55")
        assert code == 1 and out == ""
        assert err.startswith(f"frepslice: error: {url}: certificate not trusted")
        server.script[:] = answers
        code, out, err = run(capsys, str(part), "--host", url, "--api-key", "k-55",
                             "--cafile", str(certificate / "server.pem"))
    assert code == 0, err
    assert out == f"{url}: uploaded part.gcode (0.0 KiB)\n"
    assert [(m, p) for m, p, _ in server.seen] == [
        ("GET", "/api/version"), ("GET", "/api/files/local/part.gcode"),
        ("POST", "/api/files/local")]
    assert all(h["X-Api-Key"] == "k-55" for _, _, h in server.seen)


def test_a_model_is_sliced_on_the_workers_the_options_ask_for(capsys):
    code, out, err = run(capsys, "gallery:sphere", "--host", "http://pi", "--jobs", "-2")
    assert code == 1 and out == ""
    assert err == "frepslice: error: --jobs: must be 0, or 1 to 1024 (got -2)\n"
    with scripted([(200, b'{"api": "0.1"}'), (404, b""), (201, UPLOADED)]) as server:
        code, out, err = run(capsys, "gallery:sphere", "--host",
                             f"http://127.0.0.1:{server.server_port}", "--jobs", "2")
    assert code == 0, err
    assert "gallery:sphere: 100 layers" in out and "uploaded part.gcode (" in out
    assert [m for m, _, _ in server.seen] == ["GET", "GET", "POST"]
