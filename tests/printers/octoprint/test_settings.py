"""Connection settings: the file's keys, their ranges, and the command line over them."""

from __future__ import annotations

from pathlib import Path

import pytest

from printers.octoprint import ConfigError, ServerSettings, load_server_settings
from printers.octoprint.settings import RANGES


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "octoprint.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_file_is_read_and_the_command_line_overrides_it(tmp_path):
    (tmp_path / "ca.pem").write_text("x")
    config = write(tmp_path, 'host = "https://pi.local/octo/"\napi_key = "file-key"\n'
                             'folder = "/parts/"\ncafile = "ca.pem"\nretries = 1\n')
    s = load_server_settings(config, {"api_key": "cli-key", "host": None})
    assert (s.url, s.api_key, s.folder, s.retries) == ("https://pi.local/octo", "cli-key",
                                                       "parts", 1)
    assert s.cafile == tmp_path / "ca.pem"


def test_the_key_is_not_in_the_settings_repr():
    assert "secret-key" not in repr(ServerSettings("http://pi", api_key="secret-key"))


@pytest.mark.parametrize(("text", "message"), [
    ('host = "http://pi"\nport = 80\n', "unknown key 'port'"),
    ('host = "ftp://pi"\n', "host: expected an http:// or https:// address"),
    ('host = "http://user:pw@pi"\n', "not in the address"),
    ('host = "http://pi"\nfolder = "../up"\n', "folder: expected a folder below"),
    ('host = "http://pi"\napi_key = 5\n', "api_key: expected a string"),
    ('host = "http://pi"\ncafile = "missing.pem"\n', "cafile: no such file"),
    ('host = "http://pi"\nretries = 1.5\n', "retries: expected a whole number"),
    ('host = "http://pi\n', "not valid TOML"),
    ("retries = 1\n", "no print server: give --host URL or set host in"),
])
def test_bad_settings_name_the_file_and_key(tmp_path, text, message):
    config = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_server_settings(config, {})
    assert message in str(err.value)
    assert "\n" not in str(err.value)
    if "TOML" not in message and "no print server" not in message:
        assert str(err.value).startswith(str(config))


@pytest.mark.parametrize("name", sorted(RANGES))
def test_every_numeric_setting_has_a_range_that_is_enforced(tmp_path, name):
    lo, hi, _ = RANGES[name]
    assert isinstance(getattr(ServerSettings("http://pi"), name), int | float)
    for value in (lo, hi):
        load_server_settings(write(tmp_path, f'host = "http://pi"\n{name} = {value!r}\n'), {})
    for value in (lo - 1, hi + 1):
        config = write(tmp_path, f'host = "http://pi"\n{name} = {value!r}\n')
        with pytest.raises(ConfigError, match=f"{config}: {name}: expected"):
            load_server_settings(config, {})


def test_numeric_fields_are_exactly_the_ranged_ones():
    import dataclasses

    numeric = {f.name for f in dataclasses.fields(ServerSettings)
               if f.type in ("float", "int")}
    assert numeric == set(RANGES)


def test_the_readme_example_is_a_valid_settings_file(tmp_path):
    import re

    readme = (Path(__file__).resolve().parents[3] / "README.md").read_text(encoding="utf-8")
    (example,) = re.findall(r"```toml\n(.*?)```", readme, re.S)
    s = load_server_settings(write(tmp_path, example), {})
    assert (s.url, s.folder, s.api_key) == ("http://octopi.local", "frepslice", "...")
