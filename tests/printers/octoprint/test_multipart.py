"""The upload form, parsed back with the standard library's MIME parser."""

from __future__ import annotations

import email.parser
import email.policy

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from printers.octoprint.multipart import encode


def parse(body: bytes, content_type: str) -> dict[str, tuple[str | None, bytes]]:
    message = email.parser.BytesParser(policy=email.policy.HTTP).parsebytes(
        f"Content-Type: {content_type}\r\n\r\n".encode() + body)
    return {part.get_param("name", header="content-disposition"):
            (part.get_filename(), part.get_payload(decode=True))
            for part in message.iter_parts()}


@settings(max_examples=50, deadline=None)
@given(data=st.binary(max_size=2000), select=st.booleans())
def test_the_file_and_fields_come_back_unchanged(data, select):
    body, content_type = encode("file", "part.gcode", data,
                                {"select": str(select).lower(), "path": "a/b"})
    parts = parse(body, content_type)
    assert parts["file"] == ("part.gcode", data)
    assert parts["select"][1] == str(select).lower().encode()
    assert parts["path"][1] == b"a/b"


@pytest.mark.parametrize("name", ['a"b.gcode', "a\r\nb.gcode", "a\\b.gcode"])
def test_names_that_would_break_the_form_are_refused(name):
    with pytest.raises(ValueError, match="cannot send"):
        encode("file", name, b"G28\n")
