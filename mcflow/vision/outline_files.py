"""Reading the user's outline files without trusting them: JSON outlines and label-mask images.

Whatever the bytes, the result is the parsed data or an :class:`OutlineError` with one short line
naming the file and the fix; never a hang, a traceback or a library's chatter on stderr. Sizes are
checked before anything is parsed, and a PNG is checked whole (chunk checksums, a complete zlib
stream) before OpenCV decodes it, because libpng reports damage on stderr itself.
"""

from __future__ import annotations

import contextlib
import json
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np

JSON_SHAPE = '{"frame": F, "features": {"NAME": [[x, y], ...], ...}}'
# An outline file is a few KB; far bigger is not outlines, and would take long to parse.
MAX_JSON_BYTES = 16 << 20
# A mask is one frame of ids: an uncompressed 16-bit 8K TIFF is 66 MB.
MAX_MASK_BYTES = 256 << 20
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}  # colour type -> samples per pixel
_PNG_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}
_MAX_PNG_DATA = 1 << 31  # bytes of inflated image data; OpenCV refuses over 2^30 pixels anyway


class OutlineError(ValueError):
    """A user outline that cannot be used; the message names the feature (and file) and the fix."""


def show_path(path) -> str:
    """``path`` for a one-line message: quoted when it holds a newline or other control character."""
    s = str(path)
    return s if s.isprintable() else repr(s)


def read_capped(path: Path, limit: int, what: str) -> bytes:
    """The bytes of ``path``, refused by size (before reading) when over ``limit``."""
    src = show_path(path)
    try:
        size = path.stat().st_size
        if size <= limit:
            with open(path, "rb") as f:
                data = f.read(limit + 1)  # the file may have grown since stat
                size = len(data)
    except OSError as e:
        raise OutlineError(f"cannot read {src} ({e.strerror or e}); check that it is a readable file") from None
    if size > limit:
        raise OutlineError(f"{src} is {size / 2 ** 20:.0f} MB, too big for {what} (at most {limit >> 20} MB); "
                           f"give the right file")
    return data


def _one_each(src: str):
    """A json ``object_pairs_hook``: Python keeps the last of repeated keys, silently losing the others."""
    def hook(pairs):
        out = {}
        for k, v in pairs:
            if k in out:
                raise OutlineError(f"{src} gives {k!r:.40} twice in one object (JSON would keep only the last); "
                                   f"give each key once, each feature its own name")
            out[k] = v
        return out
    return hook


def read_json(path: Path):
    """Parse a JSON outline file: UTF-8, -16 or -32, with or without a byte-order mark (as JSON allows)."""
    src = show_path(path)
    raw = read_capped(path, MAX_JSON_BYTES, "an outline file")
    if not raw.strip():
        raise OutlineError(f"{src} is empty; expected {JSON_SHAPE}")
    if raw.startswith(_PNG_SIGNATURE):
        raise OutlineError(f"{src} is a PNG image, not JSON; to use it as a mask, name it with a .png suffix")
    try:
        return json.loads(raw, object_pairs_hook=_one_each(src))  # bytes: json detects the encoding
    except OutlineError:
        raise
    except json.JSONDecodeError as e:
        raise OutlineError(f"{src} is not valid JSON (line {e.lineno} column {e.colno}: {e.msg}); "
                           f"expected {JSON_SHAPE}") from None
    except UnicodeDecodeError:
        raise OutlineError(f"{src} is not UTF-8 text; give a JSON file {JSON_SHAPE} or a mask with a .png suffix") \
            from None
    except RecursionError:  # Python's parser recurses once per bracket
        raise OutlineError(f"{src} nests brackets too deeply to be outlines; expected {JSON_SHAPE}") from None
    except ValueError as e:  # e.g. an integer over Python's 4300-digit limit
        why = "a number too long to read" if "digits" in str(e) else str(e)[:80]
        raise OutlineError(f"{src} is not valid JSON ({why}); expected {JSON_SHAPE}") from None


# ---------------------------------------------------------------------- masks
def _png_chunks(raw: bytes, src: str) -> dict[bytes, list[bytes]]:
    """A PNG's chunks by type, after checking the layout and every checksum."""
    damaged = f"cannot read the mask image {src}: it is a damaged PNG"
    if not raw.startswith(_PNG_SIGNATURE):
        raise OutlineError(f"cannot read the mask image {src}: {'it is empty' if not raw else 'it is not a PNG'}; "
                           f"save the mask as PNG")
    chunks: dict[bytes, list[bytes]] = {}
    pos = len(_PNG_SIGNATURE)
    while b"IEND" not in chunks:
        if pos + 12 > len(raw):
            raise OutlineError(f"{damaged} (it is cut short); save it again")
        length, kind = struct.unpack(">I4s", raw[pos:pos + 8])
        end = pos + 12 + length
        if end > len(raw):
            raise OutlineError(f"{damaged} (it is cut short in chunk {kind.decode('latin-1')!r}); save it again")
        data = raw[pos + 8:end - 4]
        if zlib.crc32(kind + data) != struct.unpack(">I", raw[end - 4:end])[0]:
            raise OutlineError(f"{damaged} (chunk {kind.decode('latin-1')!r} fails its checksum); save it again")
        if not chunks and (kind != b"IHDR" or length != 13):
            raise OutlineError(f"{damaged} (no header); save it again")
        chunks.setdefault(kind, []).append(data)
        pos = end
    return chunks


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def _png_header(chunks, src: str) -> tuple[int, int, int, int]:
    """(width, height, bit depth, colour type) from a PNG's header, checked as libpng would."""
    width, height, depth, ctype, comp, filt, interlace = struct.unpack(">IIBBBBB", chunks[b"IHDR"][0])
    plte = chunks.get(b"PLTE", [b""])[0]
    if not (0 < width < 2 ** 31 and 0 < height < 2 ** 31 and depth in _PNG_DEPTHS.get(ctype, ())
            and comp == filt == 0 and interlace in (0, 1) and len(plte) % 3 == 0 and len(plte) <= 768
            and (ctype != 3 or plte) and b"IDAT" in chunks):
        raise OutlineError(f"cannot read the mask image {src}: it is a damaged PNG (its header is invalid); "
                           f"save it again")
    return width, height, depth, ctype


def _png_data_intact(chunks, src: str) -> None:
    """Inflate the image data, 1 MB at a time and discarding it, to check that it is whole and that
    every row (of a non-interlaced image) starts with a valid filter byte: libpng would complain
    about either on stderr."""
    width, height, depth, ctype = _png_header(chunks, src)
    interlaced = chunks[b"IHDR"][0][12] == 1
    row = (width * _PNG_CHANNELS[ctype] * depth + 7) // 8 + 1  # bytes per row, with its filter byte
    expected = height * row
    if expected > _MAX_PNG_DATA:
        raise OutlineError(f"mask {src} is {width}x{height}, too large for a mask; draw it at the video's size")
    limit = 2 * expected if interlaced else expected  # Adam7's passes add filter bytes of their own
    d, n, bad = zlib.decompressobj(), 0, False
    try:
        for data in chunks.get(b"IDAT", []):
            while data and n <= limit:
                out = d.decompress(data, 1 << 20)
                if not interlaced and out:
                    starts = np.frombuffer(out, np.uint8)[(-n) % row::row]
                    bad = bad or bool((starts > 4).any())
                n += len(out)
                data = d.unconsumed_tail
    except zlib.error:
        bad = True
    if bad or not d.eof or n > limit or (not interlaced and n != expected):
        raise OutlineError(f"cannot read the mask image {src}: it is a damaged PNG (its image data is broken or "
                           f"incomplete); save it again")


@contextlib.contextmanager
def _opencv_quiet():
    """OpenCV logs decoder complaints to stderr; our error says it better."""
    log = cv2.utils.logging
    old = log.getLogLevel()
    log.setLogLevel(log.LOG_LEVEL_SILENT)
    try:
        yield
    finally:
        log.setLogLevel(old)


def read_label_image(path: Path, image_size: tuple[int, int] | None = None) -> np.ndarray:
    """Read a label mask as (H, W) uint8 or uint16 ids.

    Accepted: single-channel 8- or 16-bit images; 1/2/4-bit greyscale PNGs (libpng scales them to
    0..255: scaled back to their ids); palette PNGs (DAVIS style: each pixel's palette index is its
    id); grey images stored as RGB(A) (alpha ignored). A PNG of the wrong size is refused from its
    header, before its data is inflated.
    """
    src = show_path(path)
    raw = read_capped(path, MAX_MASK_BYTES, "a mask")
    png = path.suffix.lower() == ".png"
    if png:
        chunks = _png_chunks(raw, src)
        width, height, depth, ctype = _png_header(chunks, src)
        _check_size(src, width, height, image_size)  # before inflating: a huge PNG is never decoded
        _png_data_intact(chunks, src)
        # Only the chunks that hold the ids: libpng warns on stderr about ancillary ones (sRGB, iCCP...).
        raw = _PNG_SIGNATURE + b"".join(_png_chunk(k, d) for k in (b"IHDR", b"PLTE", b"IDAT", b"IEND")
                                        for d in chunks.get(k, []))
    try:
        with _opencv_quiet():
            labels = cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_UNCHANGED) if raw else None
    except cv2.error:
        labels = None
    if labels is None:
        raise OutlineError(f"cannot read the mask image {src}; give an 8- or 16-bit PNG of feature ids")
    if png and ctype == 3:
        labels = _palette_ids(labels, chunks[b"PLTE"][0], src)
    if labels.ndim == 3:
        colour = labels[..., :3]
        if not (colour == colour[..., :1]).all():
            raise OutlineError(f"mask {src} is a colour image; save it as a single-channel PNG with 0 = background "
                               f"and 1..N = feature ids")
        labels = np.ascontiguousarray(labels[..., 0])
    if labels.dtype not in (np.uint8, np.uint16):
        raise OutlineError(f"mask {src} has {labels.dtype} pixels; save the feature ids as 8- or 16-bit integers")
    if png and ctype == 0 and depth < 8:
        labels = labels // (255 // (2 ** depth - 1))
    _check_size(src, labels.shape[1], labels.shape[0], image_size)
    return labels


def _check_size(src: str, width: int, height: int, image_size) -> None:
    if image_size is not None and (width, height) != tuple(image_size):
        raise OutlineError(f"mask {src} is {width}x{height} but the frames are {image_size[0]}x{image_size[1]}; "
                           f"draw the mask at the video's size")


def _palette_ids(bgr: np.ndarray, plte: bytes, src: str) -> np.ndarray:
    """Invert OpenCV's palette expansion: each pixel's colour back to its palette index."""
    pal = np.frombuffer(plte[:len(plte) // 3 * 3], np.uint8).reshape(-1, 3).astype(np.int64)
    keys = pal[:, 0] << 16 | pal[:, 1] << 8 | pal[:, 2]
    if bgr.ndim == 2:
        bgr = bgr[..., None].repeat(3, axis=2)
    if len(np.unique(keys)) != len(keys):
        raise OutlineError(f"mask {src} is a palette PNG whose palette repeats a colour, so ids are ambiguous; "
                           f"save it as a single-channel PNG with 0 = background and 1..N = feature ids")
    c = bgr[..., :3].astype(np.int64)
    px = c[..., 2] << 16 | c[..., 1] << 8 | c[..., 0]
    order = np.argsort(keys)
    at = np.clip(np.searchsorted(keys[order], px), 0, len(keys) - 1)
    if not (keys[order][at] == px).all():
        raise OutlineError(f"cannot read the mask image {src}; give an 8- or 16-bit PNG of feature ids")
    return order[at].astype(np.uint8)
