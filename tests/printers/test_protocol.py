"""Table-driven tests of line formatting and reply parsing."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from printers.protocol import (
    Busy, Capability, Echo, Error, ErrorKind, FirmwareInfo, Ok, Position, Resend, Start,
    Temperature, TemperatureReport, Unknown, Wait, checksum, format_line, parse_reply,
    strip_comment,
)  # fmt: skip


@pytest.mark.parametrize(
    ("n", "cmd", "wire"),
    [
        (0, "M110 N0", "N0 M110 N0*125"),
        (1, "G28", "N1 G28*18"),
        (7, "G1 X10 ; go", "N7 G1 X10*86"),
        (12, "  G1   X1  Y2 ", "N12 G1 X1 Y2*" + str(checksum("N12 G1 X1 Y2"))),
        (3, "M117 (note) Hi", "N3 M117 Hi*" + str(checksum("N3 M117 Hi"))),
    ],
)
def test_format_line(n: int, cmd: str, wire: str) -> None:
    assert format_line(n, cmd) == wire


@pytest.mark.parametrize(
    ("line", "stripped"),
    [("G1 X1 ; c", "G1 X1"), (";LAYER:2", ""), ("(a) M104 S200 (b)", "M104 S200"), ("", "")],
)
def test_strip_comment(line: str, stripped: str) -> None:
    assert strip_comment(line) == stripped


T21 = Temperature("T", 21.3, 0.0)
B20 = Temperature("B", 20.1, 60.0)


@pytest.mark.parametrize(
    ("line", "reply"),
    [
        ("ok", Ok()),
        ("OK", Ok()),
        ("ok N12 P15 B3", Ok(12, 15, 3)),
        ("ok T:21.30 /0.00 B:20.1/ 60 @:0 B@:0", Ok(temperatures=(T21, B20))),
        ("Resend: 42", Resend(42)),
        ("Resend:6", Resend(6)),
        ("resend: N23", Resend(23)),
        ("rs N23 expected checksum 109", Resend(23)),
        ("rs 5", Resend(5)),
        ("echo:busy: processing", Busy("processing")),
        ("busy:processing", Busy("processing")),
        ("echo:busy: paused for user", Busy("paused for user")),
        ("wait", Wait()),
        ("start", Start()),
        (" T:21.30 /0.00 B:20.1 /60.00 @:0 B@:0", TemperatureReport((T21, B20))),
        ("T:21.30/ 0.00", TemperatureReport((T21,))),
        ("Error:checksum mismatch, Last Line: 41",
         Error("checksum mismatch, Last Line: 41", ErrorKind.LINE)),
        ("Error:Line Number is not Last Line Number+1, Last Line: 9",
         Error("Line Number is not Last Line Number+1, Last Line: 9", ErrorKind.LINE)),
        ("Error:No Checksum with line number, Last Line: 3",
         Error("No Checksum with line number, Last Line: 3", ErrorKind.LINE)),
        ("Error:chec{sum mismatch, Last Line: 41",
         Error("chec{sum mismatch, Last Line: 41", ErrorKind.LINE)),
        ("Error:Thermal Runaway, system stopped! Heater_ID: 0",
         Error("Thermal Runaway, system stopped! Heater_ID: 0", ErrorKind.FATAL)),
        ("Error:Printer halted. kill() called!",
         Error("Printer halted. kill() called!", ErrorKind.FATAL)),
        ("Error:MAXTEMP triggered", Error("MAXTEMP triggered", ErrorKind.FATAL)),
        ("!! kill", Error("kill", ErrorKind.FATAL)),
        ("Cap:AUTOREPORT_TEMP:1", Capability("AUTOREPORT_TEMP", True)),
        ("Cap:EEPROM:0", Capability("EEPROM", False)),
        ("X:10.00 Y:20.50 Z:0.30 E:1.25 Count X:800 Y:1640 Z:120", Position(10.0, 20.5, 0.3, 1.25)),
        ("echo:Unknown command: \"G999\"", Echo('Unknown command: "G999"')),
        ("\x00garbage\x7f", Unknown("garbage\x7f")),
    ],
)  # fmt: skip
def test_parse_reply(line: str, reply: object) -> None:
    assert parse_reply(line) == reply


def test_parse_firmware_info() -> None:
    reply = parse_reply(
        "FIRMWARE_NAME:Marlin 2.1.2 (Jan 1) SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin "
        "PROTOCOL_VERSION:1.0 MACHINE_TYPE:Ender-3 EXTRUDER_COUNT:1"
    )
    assert isinstance(reply, FirmwareInfo)
    assert reply.name == "Marlin 2.1.2 (Jan 1)"
    assert reply.fields["MACHINE_TYPE"] == "Ender-3"
    assert reply.fields["EXTRUDER_COUNT"] == "1"


@given(
    n=st.integers(min_value=0, max_value=10**7),
    cmd=st.text(alphabet=st.sampled_from("GMXYZEF0123456789. -"), min_size=1, max_size=60),
)
def test_format_line_round_trip(n: int, cmd: str) -> None:
    """Every formatted line carries its number and a checksum Marlin accepts."""
    wire = format_line(n, cmd)
    body, star, cs = wire.rpartition("*")
    assert star == "*"
    assert int(cs) == checksum(body)
    assert body.startswith(f"N{n} ")
    assert ";" not in wire and "\n" not in wire
