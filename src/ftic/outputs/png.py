"""PNGs of ftic's figures, encoded with NumPy and zlib instead of Pillow.

Matplotlib's Agg canvas hands its pixels to Pillow, whose PNG encoder tries all five of the
format's row filters on every row and keeps the best: about two thirds of its time, for a file
a tenth smaller than one where every row uses the *Up* filter (each byte minus the one above
it), which suits line plots on a white background. :func:`encode_png` writes that file
directly, in about a third of Pillow's time (4–5 ms for a 940 × 605 figure); :func:`canvas`
gives a figure an Agg canvas whose ``savefig(..., format="png")`` uses it, so matplotlib's own
saving (its ``savefig.*`` settings, ``bbox_inches``, DPI) is unchanged: only the bytes that
encode the same pixels differ.

Importing this module does not load matplotlib.
"""

from __future__ import annotations

import functools
import struct
import zlib
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_UP = 2  # the PNG row filter "Up": each byte minus the byte above it
#: zlib level: 1 is about a third of the default level's time for files a few percent larger.
LEVEL = 1


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def encode_png(
    rgba: np.ndarray, *, dpi: float | None = None, text: dict[str, str] | None = None
) -> bytes:
    """The PNG file of an 8-bit RGBA image.

    Args:
        rgba: ``(height, width, 4)`` ``uint8`` pixels, top row first.
        dpi: written as the physical pixel size (the ``pHYs`` chunk), as Pillow does.
        text: ``tEXt`` entries (Latin-1 keys of 1–79 characters, Latin-1 values).

    Every row uses the *Up* filter (the first against a row of zeros), then one zlib stream at
    :data:`LEVEL`: any PNG reader gives back ``rgba`` exactly (checked against Pillow's
    decoder in the tests).
    """
    pixels = np.asarray(rgba)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 4 or not pixels.size:
        shape = f"{pixels.dtype} {pixels.shape}"
        raise ValueError(f"expected (height ≥ 1, width ≥ 1, 4) uint8 pixels, got {shape}")
    height, width = pixels.shape[:2]
    rows = pixels.reshape(height, 4 * width)
    filtered = np.empty((height, 4 * width + 1), dtype=np.uint8)
    filtered[:, 0] = _UP
    filtered[0, 1:] = rows[0]
    np.subtract(rows[1:], rows[:-1], out=filtered[1:, 1:])  # modulo 256, as the filter is
    parts = [_SIGNATURE, _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))]
    if dpi is not None:
        per_metre = int(dpi / 0.0254 + 0.5)
        parts.append(_chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)))
    for key, value in (text or {}).items():
        parts.append(_chunk(b"tEXt", key.encode("latin-1") + b"\0" + value.encode("latin-1")))
    parts.append(_chunk(b"IDAT", zlib.compress(filtered.data, LEVEL)))
    parts.append(_chunk(b"IEND", b""))
    return b"".join(parts)


def canvas(fig: Figure) -> Any:
    """Give ``fig`` an Agg canvas whose PNGs :func:`encode_png` writes; returns the canvas.

    ``savefig`` with ``pil_kwargs`` still goes to Pillow, as it asks.
    """
    return _canvas_class()(fig)


@functools.cache
def _canvas_class() -> type:
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    class Canvas(FigureCanvasAgg):
        def print_png(
            self,
            filename_or_obj: Any,
            *,
            metadata: Any = None,
            pil_kwargs: Any = None,
            **applied: Any,  # dpi, facecolor…: savefig has set them on the figure already
        ) -> None:
            if pil_kwargs is not None:
                super().print_png(filename_or_obj, metadata=metadata, pil_kwargs=pil_kwargs)
                return
            FigureCanvasAgg.draw(self)
            # What matplotlib writes: its name, unless the caller's metadata drops it (None).
            software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/"
            entries = {"Software": software, **(metadata or {})}
            text = {k: v for k, v in entries.items() if v is not None}
            data = encode_png(np.asarray(self.buffer_rgba()), dpi=self.figure.dpi, text=text)
            if hasattr(filename_or_obj, "write"):
                filename_or_obj.write(data)
            else:
                with open(filename_or_obj, "wb") as fh:
                    fh.write(data)

    return Canvas
