"""Deterministic PNG encoding and zip archives written atomically."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from types import TracebackType

import numpy as np
from PIL import Image

from slicer.files import atomic_file

__all__ = ["ZipWriter", "png_bytes"]

#: Every entry's timestamp: the earliest a zip can hold, so archives compare byte for byte.
EPOCH = (1980, 1, 1, 0, 0, 0)

#: zlib level of PNG data: fixed, so the bytes depend only on the pixels.
PNG_LEVEL = 6


def png_bytes(pixels: np.ndarray, *, bits: int = 8) -> bytes:
    """Encode an image as PNG without timestamps or other metadata.

    Parameters
    ----------
    pixels : (h, w) uint8 or (h, w, 3) uint8
        Grey (or RGB) values; row 0 is the top of the image.
    bits : {1, 8}
        1 writes a bilevel image (pixels >= 128 white).
    """
    if bits == 1:
        img = Image.fromarray(np.ascontiguousarray(pixels >= 128))
    else:
        img = Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8))
    buf = io.BytesIO()
    img.save(buf, format="PNG", compress_level=PNG_LEVEL, optimize=False)
    return buf.getvalue()


class ZipWriter:
    """A zip archive built in a temporary file and moved over ``path`` on success.

    Entries are added in call order with fixed timestamps and permissions; PNG
    entries are stored (already compressed), text entries deflated.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path).resolve()
        self._file = atomic_file(self.path)
        self.zip = zipfile.ZipFile(self._file.__enter__(), "w")

    def add(self, name: str, data: bytes | str, *, compress: bool | None = None) -> None:
        """Add the entry ``name``; ``compress`` defaults to False for ``.png``, else True."""
        if isinstance(data, str):
            data = data.encode("utf-8")
        if compress is None:
            compress = not name.endswith(".png")
        info = zipfile.ZipInfo(name, date_time=EPOCH)
        info.compress_type = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
        info.external_attr = 0o644 << 16
        self.zip.writestr(info, data, compress_type=info.compress_type, compresslevel=6)

    def __enter__(self) -> ZipWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            self.zip.close()
        except BaseException as err:
            self._file.__exit__(type(err), err, err.__traceback__)
            raise
        # The archive replaces the target only if it was built without an error.
        self._file.__exit__(kind, exc, tb)
