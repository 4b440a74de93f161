"""Names and argument kinds of HyperFun's built-in and library functions.

Kinds: ``R`` a real expression, ``A`` an array name. Names are lower-case (the
language is case-insensitive). The table follows the reference interpreter's
registration list, so unregistered library sources (``hfFMapBlob``) and
commented-out ones (``hfCubicBSpline``, ``hfVoxel``) are unknown functions.
"""

from __future__ import annotations

__all__ = ["ATTRIBUTES", "BUILTINS", "LIBRARY", "QUIRK_NOTES", "VALUE_ATTRIBUTES", "signature"]

BUILTINS: dict[str, str] = {
    **dict.fromkeys(("sqrt exp log logd sin cos tan asin acos atan abs sinh cosh tanh sign "
                     "ceil floor int frac").split(), "R"),
    **dict.fromkeys(("mod", "max", "min", "atan2"), "RR"),
}

_LIB = """
hfsphere AAR; hfellipsoid AARRR; hftorusx AARR; hftorusy AARR; hftorusz AARR;
hfellcylx AARR; hfellcyly AARR; hfellcylz AARR; hfcylinderx AAR; hfcylindery AAR;
hfcylinderz AAR; hfblock AARRR; hfblobby AAAAAAR; hfmetaball AAAAAAR; hfsoft AAAAAR;
hfscale3d ARRR; hfshift3d ARRR; hfrotate3dx AR; hfrotate3dy AR; hfrotate3dz AR;
hfblenduni RRRRR; hfblendint RRRRR; hftwistx ARRRR; hftwisty ARRRR; hftwistz ARRRR;
hfstretch3d AARRR; hftaperx ARRRR; hftapery ARRRR; hftaperz ARRRR;
hfconvpoint AAAR; hfconvline AAAAR; hfconvarc AAAAAAAR; hfconvtriangle AAAR;
hfbeziervolume ARRRAA; hfconvliner AAAR; hfconvcurve AAAR; hfconvmesh AAAAR;
hfnoiseg ARRR; hfsuperell AARRRRR; hfconex AAR; hfconey AAR; hfconez AAR;
hfellconex AARR; hfellconey AARR; hfellconez AARR; hfspacemapcubic AAAA;
hfspacemapexp AAAA;
hfa_wave RRRR; hfa_checkerboard AAAAAA; hfa_union RRAAAR; hfa_crackles AARAA;
hfa_circles AAAA; hfa_noiseg ARR; hfa_noisep A; hfa_turbulence AR; hfa_setcolor RARRR;
hfa_setattributes RAA; hfa_lerp AAARRR; hfa_cerp AAARRR; hfa_clamp RRR; hfa_floor R;
hfa_pulse RRR; hfa_lookuptable RAAA; hfa_smoothlookuptable RAAA; hfa_step RR;
hfa_smoothstep RRR; hfa_modulo RR; hfa_spline AARRR; hfa_rgbtohsv AA; hfa_hsvtorgb AA;
hfdconex AAR; hfdconey AAR; hfdconez AAR; hfdcylinder AAAR; hfdellipsoid AARRR;
hfdtorusx AARR; hfdtorusy AARR; hfdtorusz AARR; hfduni RRRR; hfdint RRRR; hfdsub RRRR;
hfdblenduni RRR; hfdblendint RRR; hfsawtooth RRRR
"""

LIBRARY: dict[str, str] = dict(
    item.split() for item in _LIB.replace("\n", " ").split(";") if item.strip()
)


#: Every attribute function (``hfA_*``, for colours and materials in ``s``).
ATTRIBUTES = frozenset(name for name in LIBRARY if name.startswith("hfa_"))

#: Attribute functions that only compute a value (Ebert's shading toolbox); the
#: others write attribute arrays, and some return a value as well.
VALUE_ATTRIBUTES = frozenset(
    ("hfa_clamp", "hfa_pulse", "hfa_step", "hfa_smoothstep", "hfa_modulo", "hfa_floor"))

#: Attribute functions whose reference behaviour surprises: the parser notes each use.
QUIRK_NOTES: dict[str, str] = {
    "hfa_cerp": "hfA_Cerp interpolates linearly, as hfA_Lerp (the reference registers it "
                "with hfA_Lerp's code)",
    "hfa_noisep": "hfA_NoiseP uses fixed noise tables (seed 1); the reference seeds its "
                  "tables from the clock, so its values change from run to run",
    "hfa_turbulence": "hfA_Turbulence uses fixed noise tables (seed 1); the reference seeds "
                      "its tables from the clock, so its values change from run to run",
    "hfa_crackles": "hfA_Crackles sets the item after the bands of its attribute array to "
                    "1.1 on every call, as the reference does",
    "hfa_circles": "hfA_Circles sets the item after the bands of its attribute array to "
                   "1.1 on every call, as the reference does",
}


def signature(name: str) -> str | None:
    """Argument kinds of function ``name`` (lower-case), or None if unknown."""
    return BUILTINS.get(name) or LIBRARY.get(name)
