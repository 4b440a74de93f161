"""An upload that breaks off: nothing is left half-uploaded or selected on the server."""

from __future__ import annotations

import pytest

from printers.octoprint import OctoPrint, ServerSettings, UploadInterrupted, send
from tests.helpers.http_servers import Scripted, scripted


class BreaksUploads(Scripted):
    """Reads part of each upload and hangs up; other requests follow the script."""

    def do_POST(self) -> None:
        self.server.seen.append((self.command, self.path, dict(self.headers)))
        self.rfile.read(100)
        self.close_connection = True
        self.connection.close()


NO, YES = (404, b"Not found"), (200, b"{}")


@pytest.mark.parametrize(("before", "stored", "said"), [
    (NO, NO, "nothing was stored on the server"),
    (NO, YES, "the partial upload was deleted from the server"),
    (YES, YES, "parts/part.gcode on the server is the earlier file or a partial upload: "
               "check it"),
    ((500, b"Internal error"), YES, "is the earlier file or a partial upload: check it"),
])
def test_a_broken_upload_is_cleaned_up_and_said(before, stored, said):
    # The version (the key checked), the file looked for before and after the upload, its
    # deletion when it is there and was not before.
    script = [(200, b'{"api": "0.1"}'), before, stored, (204, b"")]
    with scripted(script, handler=BreaksUploads) as server:
        client = OctoPrint(ServerSettings(f"http://127.0.0.1:{server.server_port}",
                                          api_key="k", retries=1, backoff=0.0))
        with pytest.raises(UploadInterrupted) as err:
            send(client, "part.gcode", b"G1 X1\n" * 10000, folder="parts")
    message = str(err.value)
    assert message.startswith("the upload of parts/part.gcode broke off: ")
    assert message.endswith(said) and "\n" not in message
    methods = [m for m, _, _ in server.seen]
    assert methods[:4] == ["GET", "GET", "POST", "POST"]  # one retry: no print to start
    deleted = before is NO and stored is YES
    assert methods[4:] == ["GET", "DELETE"] if deleted else ["GET"]
    assert server.seen[4][1] == "/api/files/local/parts/part.gcode"
