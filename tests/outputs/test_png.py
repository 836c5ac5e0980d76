"""ftic's PNG encoder (:mod:`ftic.outputs.png`): any reader gives back the pixels it was given, and
a
figure saved through ftic's canvas is, pixel for pixel and in its metadata, what matplotlib's
own Agg canvas saves through Pillow."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from ftic.outputs.png import canvas, encode_png


def _decoded(data: bytes) -> tuple[np.ndarray, dict]:
    image = Image.open(io.BytesIO(data))
    image.load()
    assert image.format == "PNG" and image.mode == "RGBA"
    return np.asarray(image), dict(image.info)


@settings(max_examples=60, deadline=None)
@given(
    height=st.integers(1, 40),
    width=st.integers(1, 40),
    seed=st.integers(0, 2**32 - 1),
    flat=st.booleans(),
)
def test_pillow_reads_back_the_pixels_it_was_given(
    height: int, width: int, seed: int, flat: bool
) -> None:
    rng = np.random.default_rng(seed)
    if flat:  # long runs of one colour, as a figure's background, with a few lines drawn
        rgba = np.full((height, width, 4), 255, dtype=np.uint8)
        rgba[rng.integers(0, height, 3), :, :3] = rng.integers(0, 256, 3, dtype=np.uint8)
    else:  # every byte different: each row's Up filter wraps modulo 256
        rgba = rng.integers(0, 256, (height, width, 4), dtype=np.uint8)
    pixels, info = _decoded(encode_png(rgba))
    assert np.array_equal(pixels, rgba)
    assert "dpi" not in info


def test_a_view_of_other_pixels_is_encoded_as_its_values() -> None:
    big = np.arange(6 * 10 * 4, dtype=np.uint8).reshape(6, 10, 4)
    view = big[::2, 1::3]  # not contiguous
    assert np.array_equal(_decoded(encode_png(view))[0], view)


def test_dpi_and_text_are_written_as_pillow_reads_them() -> None:
    rgba = np.zeros((3, 2, 4), dtype=np.uint8)
    _, info = _decoded(encode_png(rgba, dpi=110, text={"Software": "ftic", "Title": "é"}))
    assert info["Software"] == "ftic" and info["Title"] == "é"
    assert info["dpi"] == pytest.approx((110, 110), abs=0.01)  # pixels per metre, rounded


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((2, 2, 3), dtype=np.uint8),  # RGB
        np.zeros((2, 2, 4), dtype=np.float64),
        np.zeros((0, 2, 4), dtype=np.uint8),
        np.zeros((2, 4), dtype=np.uint8),
    ],
)
def test_other_arrays_are_refused(bad: np.ndarray) -> None:
    with pytest.raises(ValueError, match="uint8 pixels"):
        encode_png(bad)


def _figure(ours: bool):  # type: ignore[no-untyped-def]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.0, 2.0), dpi=90)
    canvas(fig) if ours else FigureCanvasAgg(fig)
    ax = fig.subplots()
    t = np.linspace(0, 1, 200)
    ax.plot(t, np.sin(9 * t), label="sin")
    ax.plot(t, np.cos(5 * t) + 0.3, lw=0.5, label="cos")
    ax.set_title("τ, q̇ and ‖fₕ‖")
    ax.legend()
    return fig


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"dpi": 61},
        {"facecolor": "0.8", "metadata": {"Title": "a run"}},
        {"metadata": {"Software": None}},
        {"bbox_inches": "tight", "transparent": True},
    ],
)
def test_ftic_canvas_saves_the_pixels_and_metadata_matplotlib_saves(kwargs: dict) -> None:
    saved = []
    for ours in (False, True):
        buf = io.BytesIO()
        _figure(ours).savefig(buf, format="png", **kwargs)
        saved.append(buf.getvalue())
    (theirs, their_info), (mine, my_info) = (_decoded(b) for b in saved)
    assert theirs.shape == mine.shape and np.array_equal(theirs, mine)
    assert my_info == their_info
    assert saved[0] != saved[1]  # Pillow did not write ours


def test_ftic_canvas_saves_to_a_path_and_leaves_pillow_options_to_pillow(tmp_path: Path) -> None:
    fig = _figure(True)
    fig.savefig(tmp_path / "a.png")
    fig.savefig(str(tmp_path / "b.png"))
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    pillow = {"pil_kwargs": {"compress_level": 9}}
    fig.savefig(tmp_path / "c.png", **pillow)
    _figure(False).savefig(tmp_path / "d.png", **pillow)
    assert (tmp_path / "c.png").read_bytes() == (tmp_path / "d.png").read_bytes()
    first = _decoded((tmp_path / "a.png").read_bytes())[0]
    assert np.array_equal(first, _decoded((tmp_path / "c.png").read_bytes())[0])
