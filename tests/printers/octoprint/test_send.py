"""An upload that breaks off: nothing is left half-uploaded or selected on the server."""

from __future__ import annotations

import pytest

from printers.octoprint import OctoPrint, ServerSettings, UploadInterrupted, send
from tests.printers.octoprint.test_http import Scripted, scripted


class BreaksUploads(Scripted):
    """Reads part of each upload and hangs up; other requests follow the script."""

    def do_POST(self) -> None:
        self.server.seen.append((self.command, self.path, dict(self.headers)))
        self.rfile.read(100)
        self.close_connection = True
        self.connection.close()

    do_DELETE = Scripted.do_GET


@pytest.mark.parametrize(("stored", "said"), [
    ((404, b"Not found"), "nothing was stored on the server"),
    ((200, b"{}"), "the partial upload was deleted from the server"),
])
def test_a_broken_upload_is_cleaned_up_and_said(stored, said):
    # The version (the key checked), the file looked for, its deletion when it is there.
    script = [(200, b'{"api": "0.1"}'), stored, (204, b"")]
    with scripted(script) as server:
        server.RequestHandlerClass = BreaksUploads
        client = OctoPrint(ServerSettings(f"http://127.0.0.1:{server.server_port}",
                                          api_key="k", retries=1, backoff=0.0))
        with pytest.raises(UploadInterrupted) as err:
            send(client, "part.gcode", b"G1 X1\n" * 10000, folder="parts")
    message = str(err.value)
    assert message.startswith("the upload of parts/part.gcode broke off: ")
    assert message.endswith(said) and "\n" not in message
    methods = [m for m, _, _ in server.seen]
    assert methods[:3] == ["GET", "POST", "POST"]  # one retry: nothing had started printing
    assert methods[3:] == (["GET"] if stored[0] == 404 else ["GET", "DELETE"])
    assert server.seen[3][1] == "/api/files/local/parts/part.gcode"
