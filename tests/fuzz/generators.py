"""Seeded generators of hostile inputs, one per kind, each a :class:`~tests.fuzz.runner.Case`.

Every generator takes a ``random.Random`` and returns a case whose files and
arguments depend only on it, so a seed and an index reproduce a case. The
commands are the cheapest that read the input the way a user's command does
(small renders, coarse slices via ``--set``), so hundreds of cases stay fast.
"""

from __future__ import annotations

import io
import random
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

from tests.fuzz.mutate import (
    COARSE,
    NASTY_NUMBERS,
    NASTY_TEXT,
    RENDER,
    SMALL_MODEL,
)
from tests.fuzz.mutate import mutate as _mutate
from tests.fuzz.mutate import number as _number
from tests.fuzz.runner import Case

__all__ = ["COARSE", "GENERATORS", "KINDS", "SMALL_MODEL", "cases", "save"]

# -- HyperFun ---------------------------------------------------------------------------
_HF_ALPHABET = ["(", ")", "[", "]", "{", "}", ";", ",", "=", "+", "-", "*", "/", "^", "&", "|",
                "~", "\\", "x[1]", "x[2]", "a[1]", "a[9999]", "s[1]", "if", "then", "else",
                "endif", "while", "loop", "endloop", "array", "hfSphere(x, c, 1)",
                "hfBlock(x, v, 1, 1, 1)", "sqrt(-1)", "exp(1000)", "log(0)", "1/0", "0^-1",
                "my_model", "my_model(x, a)", "\n", " "]
_HF_EXTRA = [
    "my_model(x[3], a[1])\n{\n  i = 0;\n  while (i < {n}) loop i = i + 1; endloop;\n"
    "  my_model = 9 - (x[1]^2 + x[2]^2 + x[3]^2);\n}\n",
    "my_model(x[3], a[1])\n{\n  array c[3];\n  c = [0, 0, 0];\n"
    "  my_model = hfSphere(x, c, {n});\n}\n",
    "my_model(x[3], a[1])\n{\n  my_model = {n} - (x[1]^2 + x[2]^2 + x[3]^2)^{n};\n}\n",
    "my_model(x[3], a[{n}])\n{\n  my_model = a[1] - x[1]*x[1];\n}\n",
]


def _hyperfun_sources() -> list[str]:
    from tests.helpers.paths import shared_path

    folder = shared_path("models", "hyperfun")
    found = sorted(p.read_text(encoding="utf-8") for p in folder.glob("*.hf")) \
        if folder.is_dir() else []
    return found or ["my_model(x[3], a[1])\n{\n  my_model = 9 - (x[1]^2 + x[2]^2 + x[3]^2);\n}\n"]


def hyperfun(rng: random.Random, sources: list[str]) -> Case:
    """A HyperFun source mutated from the shared models (or built from nasty templates),
    rendered small, sliced coarse one time in five."""
    mode = rng.random()
    if mode < 0.25:
        text = rng.choice(_HF_EXTRA).replace("{n}", rng.choice(NASTY_NUMBERS + ["3", "1e6"]))
    elif mode < 0.5:  # one number changed: the source still parses, the model changes
        text = rng.choice(sources)
        spots = [k for k, c in enumerate(text) if c.isdigit()]
        if spots:
            k = rng.choice(spots)
            text = text[:k] + _number(rng, 5.0) + text[k + 1:]
    else:
        text = _mutate(rng, rng.choice(sources), _HF_ALPHABET)
    extra: tuple[str, ...] = ()
    if rng.random() < 0.2:
        extra = ("--bbox=" + ",".join(rng.choice(["-5", "5", "-1e300", "1e300", "nan", "0"])
                                      for _ in range(6)),)
    elif rng.random() < 0.2:
        extra = ("--param", ",".join(_number(rng, 1) for _ in range(rng.randint(1, 5))))
    raw = text.encode("utf-8", "surrogatepass") if rng.random() < 0.9 else \
        text.encode("utf-8") + bytes([rng.randrange(128, 256)])
    if rng.random() < 0.2:
        args = ("slice", "m.hf", "-o", "out.gcode", *COARSE, *extra)
    else:
        args = ("render", "m.hf", "-o", "out.png", *RENDER, *extra)
    return Case("hyperfun", "mutated source", args, {"m.hf": raw})


# -- profiles and --set -----------------------------------------------------------------
def _profile_keys() -> list[tuple[str, str, object]]:
    from slicer.settings.fdm import load_profile

    out = []
    for full, value in load_profile("prusa-mk3s").values().items():
        sec, key = full.split(".", 1)
        out.append((sec, key, value))
    return out


def _toml_value(rng: random.Random, value: object) -> str:
    if isinstance(value, bool):
        return rng.choice(["true", "false", "1", '"yes"', "tru"])
    if isinstance(value, int | float):
        return _number(rng, float(value))
    return rng.choice(['"x"', '""', '"a\\nb"', "'''x\ny'''", '"' + "g" * 3000 + '"',
                       '"{temperature.nozzle}"', '"{nope}"', "[1, 2]", "{a = 1}",
                       '"M104 S{temperature.nozzle}\\nG28"'])


def profile(rng: random.Random, keys: list[tuple[str, str, object]]) -> Case:
    """A profile TOML of a few settings, some hostile, sometimes mangled as text or bytes;
    sliced (one time in three) or rendered, which reads the same profile."""
    lines = []
    if rng.random() < 0.3:
        lines.append("inherits = " + rng.choice(['"ender3-v2"', '""', '"p.toml"', "3"]))
    by_section: dict[str, list[str]] = {}
    for sec, key, value in rng.sample(keys, rng.randint(1, 4)):
        by_section.setdefault(sec, []).append(f"{key} = {_toml_value(rng, value)}")
    if rng.random() < 0.1:
        by_section.setdefault(rng.choice(["colour", "print", ""]), []).append("x = 1")
    for sec, body in by_section.items():
        lines.append(f"[{sec}]")
        lines.extend(body)
    text = "\n".join(lines) + "\n"
    if rng.random() < 0.3:
        text = _mutate(rng, text, ["[", "]", "=", '"', "\n", "#", ".", " ", "x"])
    raw = text.encode("utf-8")
    if rng.random() < 0.1:
        raw = raw.replace(b"\n", rng.choice([b"\xff\n", b"\r", b"\x00", b"\xc3"]), 1)
    if rng.random() < 0.35:  # the profile is checked whole before --set applies
        args = ("slice", "m.py", "-p", "p.toml", "-o", "out.gcode", *COARSE)
    else:
        args = ("render", "m.py", "-p", "p.toml", "-o", "out.png", *RENDER)
    return Case("profile", "hostile TOML", args, {"p.toml": raw, "m.py": SMALL_MODEL})


def set_values(rng: random.Random, keys: list[tuple[str, str, object]]) -> Case:
    """``--set`` items with hostile values, keys and shapes (several lines, no '=', ...)."""
    items: list[str] = []
    for sec, key, value in rng.sample(keys, rng.randint(1, 3)):
        name = f"{sec}.{key}" if rng.random() < 0.5 else key
        text = _toml_value(rng, value) if rng.random() < 0.8 else rng.choice(
            NASTY_TEXT + NASTY_NUMBERS)
        shape = rng.randrange(20)
        if shape == 0:
            item = f"{name}={text}\n{rng.choice(keys)[1]}=3"
        elif shape == 1:
            item = name
        elif shape == 2:
            item = f"={text}"
        elif shape == 3:
            item = f"{name}{rng.choice(NASTY_TEXT)}={text}"
        else:
            item = f"{name}={text}"
        items += ["--set", item.replace("\x00", "")]  # argv cannot hold NUL
    if rng.random() < 0.4:
        args = ("slice", "m.py", "-o", "out.gcode", *COARSE, *items)
    else:
        args = ("render", "m.py", "-o", "out.png", *RENDER, *items)
    return Case("set", "hostile --set", args, {"m.py": SMALL_MODEL})


# -- meshes -----------------------------------------------------------------------------
def _box_mesh(rng: random.Random) -> tuple[list[tuple[float, float, float]],
                                            list[tuple[int, int, int]]]:
    s = rng.choice([2.0, 5.0])
    v = [(x * s, y * s, z * s) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    f = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
         (2, 6, 3), (3, 6, 7), (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    return v, f


def _nasty_float(rng: random.Random, x: float) -> float:
    return rng.choice([x, x, x, float("nan"), float("inf"), 1e30, -1e30, 1e-30, 0.0])


def mesh(rng: random.Random) -> Case:
    """A small box as binary or ASCII STL, OBJ or 3MF, with values, counts and structure
    corrupted; sliced coarse."""
    v, f = _box_mesh(rng)
    if rng.random() < 0.5:
        v = [tuple(_nasty_float(rng, c) if rng.random() < 0.1 else c for c in p) for p in v]
    if rng.random() < 0.3:
        f = [tuple(rng.choice([i, i, i, -1, 8, 10 ** 6]) for i in t) for t in f]
    fmt = rng.choice(["stl", "astl", "obj", "3mf"])
    if fmt == "stl":
        body = b"".join(struct.pack("<12fH", 0, 0, 0, *v[a % 8], *v[b % 8], *v[c % 8], 0)
                        for a, b, c in f)
        count = rng.choice([len(f), len(f), 0, 10 ** 9, len(f) + 1, 2 ** 32 - 1])
        data = b"\0" * 80 + struct.pack("<I", count) + body
        if rng.random() < 0.3:
            data = data[:rng.randrange(len(data))]
        name = "m.stl"
    elif fmt == "astl":
        facets = "".join("facet normal 0 0 0\nouter loop\n" + "".join(
            f"vertex {' '.join(map(str, v[i % 8]))}\n" for i in t) + "endloop\nendfacet\n"
            for t in f)
        text = _mutate(rng, f"solid m\n{facets}endsolid m\n", ["vertex", "1e999", "\n", " "])
        data, name = text.encode("utf-8", "surrogatepass"), "m.stl"
    elif fmt == "obj":
        text = "".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(
            f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
        text = _mutate(rng, text, ["v", "f", "vt", "/", "-1", "0", "\n", " "])
        data, name = text.encode("utf-8", "surrogatepass"), "m.obj"
    else:
        data, name = _threemf(rng, v, f), "m.3mf"
    return Case("mesh", f"corrupted {fmt}", ("slice", name, "-o", "out.gcode", *COARSE),
                {name: data})


def _threemf(rng: random.Random, v: list, f: list) -> bytes:
    verts = "".join(f'<vertex x="{x}" y="{y}" z="{z}"/>' for x, y, z in v)
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in f)
    transform = rng.choice(["", ' transform="1 0 0 0 1 0 0 0 1 0 0 0"',
                            ' transform="nan 0 0 0 1 0 0 0 1 0 0 0"', ' transform="1 2"'])
    items = "".join(f'<item objectid="{rng.choice([1, 1, 2, 99])}"{transform}/>'
                    for _ in range(rng.choice([1, 2, 100])))
    model = (f'<?xml version="1.0"?><model unit="{rng.choice(["millimeter", "inch", "x"])}" '
             'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
             f'<resources><object id="1" type="model"><mesh><vertices>{verts}</vertices>'
             f'<triangles>{tris}</triangles></mesh></object></resources>'
             f'<build>{items}</build></model>')
    model = _mutate(rng, model, ["<", ">", '"', "&", "/", "id=", " ", "x"]) \
        if rng.random() < 0.4 else model
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("3D/3dmodel.model", model)
    data = buf.getvalue()
    return data[:rng.randrange(len(data))] if rng.random() < 0.15 else data


# -- G-code -----------------------------------------------------------------------------
_GCODE_LINES = [
    ";LAYER:{n}", ";LAYER_CHANGE", ";TYPE:{t}", ";WIDTH:{n}", ";HEIGHT:{n}", ";Z:{n}",
    "G1 X{n} Y{n} E{n}", "G1 X{n} E0.1 F{n}", "G0 X{n} Y{n}", "G2 X{n} Y{n} I{n} J{n} E0.1",
    "G3 X{n} Y{n} R{n} E0.1", "G92 E{n}", "M82", "M83", "M106 S{n}", "M106 P{n} S{n}",
    "M107", "G1 Z{n}", "M73 P{n} R{n}", "G01 X{n}", "g1 x{n} e{n}", "G{n}", "M{n}",
    "; estimated printing time (normal mode) = {n}d {n}h", "({t}) G1 X1", "N{n} G1 X1*{n}",
]
_TYPES = ["Perimeter", "External perimeter", "Support material", "WALL-OUTER", "", "x" * 300,
          "\u00e9"]
_SAFE = ["1", "5", "10", "0.2", "0.45", "-3", "20", "100"]


def _gcode_text(rng: random.Random) -> str:
    lines = ["G28", "M83", ";LAYER:0", ";TYPE:Perimeter", "G1 X10 Y0 E0.5 F1200"]
    for _ in range(rng.randint(5, 60)):
        template = rng.choice(_GCODE_LINES)
        while "{n}" in template:
            n = rng.choice(NASTY_NUMBERS) if rng.random() < 0.15 else rng.choice(_SAFE)
            template = template.replace("{n}", n, 1)
        lines.append(template.replace("{t}", rng.choice(_TYPES)))
    if rng.random() < 0.1:  # many layers
        lines += [f";LAYER:{i}\nG1 X{i % 7} Y1 E0.1" for i in range(rng.choice([50, 500]))]
    return "\n".join(lines) + "\n"


def gcode_preview(rng: random.Random) -> Case:
    """A G-code program of plausible and hostile lines, previewed small."""
    spec = rng.choice(["all", "all", "0", "every:3", "0-2", "0-100000000000", "1,1,1", "x",
                       "every:0", "9" * 30, "-1"])
    size = rng.choice(["64", "64", "100", "0", "-5", "200000"])
    out = rng.choice(["out.png", "out.png", "layers"])
    args = ("preview", "t.gcode", "-o", out, "--layers", spec, f"--size={size}")
    if rng.random() < 0.2:
        args += ("--travel",)
    return Case("gcode-preview", "hostile G-code", args,
                {"t.gcode": _gcode_text(rng).encode("utf-8", "surrogatepass")})


def gcode_print(rng: random.Random) -> Case:
    """A G-code program read by ``print`` up to opening a port that does not exist: every
    line is counted and checked before the port is opened."""
    args = ("print", "t.gcode", "--port", "/dev/ttyFUZZ-none")
    if rng.random() < 0.2:
        args += ("--resume-layer", rng.choice(["0", "3", "999999999"]))
    return Case("gcode-print", "hostile G-code", args,
                {"t.gcode": _gcode_text(rng).encode("utf-8", "surrogatepass")})


def bitmap_preview(rng: random.Random) -> Case:
    """A bitmap stack (a zip of PNG layers and ``manifest.json``) with its manifest and
    images corrupted, previewed small."""
    import json

    from PIL import Image

    image = io.BytesIO()
    Image.new("1", (rng.choice([1, 8, 40]), rng.choice([1, 8, 40])), 1).save(image, "PNG")
    entries = [{"index": i, "file": f"layers/{i:05d}.png", "z_mm": 0.1 * (i + 1)}
               for i in range(rng.randint(1, 4))]
    manifest: dict = {"format": "frepslice-bitmap-stack", "pixel_pitch_mm": 0.05,
                      "layers": entries}
    for _ in range(rng.choice([0, 0, 1, 1, 2, 3])):
        key = rng.choice(["format", "pixel_pitch_mm", "layers", "index", "file", "z_mm"])
        value = rng.choice([None, 0, -1, 1e300, "nan", [], {}, "x", 10 ** 30, True, [1]])
        if key in ("index", "file", "z_mm") and entries:
            rng.choice(entries)[key] = value
        else:
            manifest[key] = value
    text = json.dumps(manifest)
    if rng.random() < 0.2:
        text = _mutate(rng, text, ["{", "}", "[", "]", '"', ",", ":", "NaN", "1e999"])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("manifest.json", text)
        names = {e["file"] for e in entries if isinstance(e.get("file"), str)}
        for name in sorted(names)[:rng.choice([0, 1, 4, 4, 4])]:
            zf.writestr(name, image.getvalue() if rng.random() < 0.9 else b"\x89PNG garbage")
    args = ("preview", "s.zip", "-o", "out.png", "--size", "64", "--layers",
            rng.choice(["all", "0", "0-3", "every:2"]))
    return Case("bitmap-preview", "corrupted stack", args, {"s.zip": buf.getvalue()})


#: Where :func:`gcode_sim` cases print: the test serves a simulated printer there.
SIM_PORT = "ttySIM"


def gcode_sim(rng: random.Random) -> Case:
    """A G-code program streamed to the simulated printer (``frepslice simulate``), served
    at ``SIM_PORT`` in the case's folder by the test."""
    return Case("gcode-sim", "hostile G-code", ("print", "t.gcode", "--port", SIM_PORT),
                {"t.gcode": _gcode_text(rng).encode("utf-8", "surrogatepass")})


# -- Python models ----------------------------------------------------------------------
_PY_SHAPES = ["frep.sphere({n})", "frep.box(({n}, {n}, {n}))", "frep.cylinder({n}, {n})",
              "frep.torus({n}, {n})", "frep.cone({n}, {n})",
              "frep.sphere(3).translate(({n}, 0, 0))",
              "frep.sphere(3).scale({n})", "frep.sphere(3).rotate_x({n})",
              "frep.Shape(frep.X * {n} - frep.Y, frep.Box.of((-5,) * 3, (5,) * 3))",
              "frep.sphere(3) - frep.sphere({n})"]
_PY_NUMBERS = ["3", "2.5", "float('nan')", "float('inf')", "-3", "0", "1e300", "1e-300",
               "10**400", "'3'", "None", "[3]", "True"]


def python_model(rng: random.Random) -> Case:
    """A Python model built from primitives with hostile parameters, or one that misbehaves
    while loading (raises, defines no model, defines something else)."""
    body = rng.choice(_PY_SHAPES)
    while "{n}" in body:
        body = body.replace("{n}", rng.choice(_PY_NUMBERS) if rng.random() < 0.4 else "3", 1)
    tail = rng.choice(["", "", "", "raise ValueError('x' * 5000)", "del model", "model = 3",
                       "import sys; sys.exit(3)", "model = model | model", "1/0"])
    text = f"import frep\nmodel = {body}\n{tail}\n"
    if rng.random() < 0.3:
        args = ("slice", "m.py", "-o", "out.gcode", *COARSE)
    else:
        args = ("render", "m.py", "-o", "out.png", *RENDER)
    return Case("python", "hostile model", args, {"m.py": text.encode()})


def _cached(make: Callable[[], object]) -> Callable[[], object]:
    memo: list[object] = []

    def get() -> object:
        if not memo:
            memo.append(make())
        return memo[0]
    return get


_sources = _cached(_hyperfun_sources)
_keys = _cached(_profile_keys)

#: Each kind's generator of one case from a random source, and its default run count.
GENERATORS: dict[str, tuple[Callable[[random.Random], Case], int]] = {
    "hyperfun": (lambda rng: hyperfun(rng, _sources()), 40),  # type: ignore[arg-type]
    "profile": (lambda rng: profile(rng, _keys()), 50),  # type: ignore[arg-type]
    "set": (lambda rng: set_values(rng, _keys()), 50),  # type: ignore[arg-type]
    "mesh": (mesh, 30),
    "gcode-preview": (gcode_preview, 50),
    "gcode-print": (gcode_print, 30),
    "bitmap-preview": (bitmap_preview, 30),
    "python": (python_model, 20),
}
KINDS = tuple(GENERATORS)


def cases(kind: str, runs: int, seed: int) -> list[Case]:
    """``runs`` cases of ``kind``; case ``i`` comes from ``random.Random(f"{seed}:{kind}:{i}")``
    so that any one is made again alone."""
    make = GENERATORS[kind][0]
    out = []
    for i in range(runs):
        case = make(random.Random(f"{seed}:{kind}:{i}"))
        out.append(Case(case.kind, f"{case.name} #{i} (seed {seed})", case.args, case.files,
                        case.env))
    return out


def save(case: Case, folder: Path) -> Path:
    """Write ``case``'s files and command to ``folder`` (to turn it into a regression)."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in case.files.items():
        (folder / name).write_bytes(data)
    (folder / "command.txt").write_text(" ".join(case.args) + "\n", encoding="utf-8")
    return folder
