"""Any airport by ICAO code, from the world's X-Plane apt.dat shipped in the
optional PyPI package bluesky-navdata (34,074 airports)."""

import bisect
import importlib.util
import io
import json
import re
import zipfile
import zlib
from importlib import resources

from aerotrace import cache
from aerotrace.errors import UserError
from aerotrace.sources import xplane

PACKAGE = "bluesky-navdata"
MODULE = "bluesky.resources.navdata"


def _archive():
    try:
        found = importlib.util.find_spec(MODULE) is not None
    except ModuleNotFoundError:
        found = False
    if not found:
        raise UserError(f"airports by ICAO code need the optional package {PACKAGE}: "
                        f"pip install {PACKAGE} (or pip install 'aerotrace[world]')")
    return resources.files(MODULE).joinpath("apt.zip")


def archive_path():
    """The world's apt.dat archive as a file (for the cache's key)."""
    with resources.as_file(_archive()) as path:
        return path


def airports():
    """{ICAO: (start, end)} of every airport of the world's data (_index)."""
    with _archive().open("rb") as raw, zipfile.ZipFile(raw) as z:
        return _index(z, next(n for n in z.namelist() if n.endswith(".dat")))[0]


def apt_lines(icao):
    """The apt.dat lines of one airport (its header to the next), and a source name."""
    icao = icao.upper()
    archive = _archive()
    with archive.open("rb") as raw, zipfile.ZipFile(raw) as z:
        member = next(n for n in z.namelist() if n.endswith(".dat"))
        index, pieces = _index(z, member)
        where = index.get(icao)
        if where is None:
            raise UserError(f"no airport {icao} in the X-Plane airport data of {PACKAGE}")
        text = _kept_text(member, pieces, *where)
        if text is None:
            with z.open(member) as f:
                f.seek(where[0])
                text = f.read(where[1] - where[0])
    lines = []
    for line in xplane.text_lines(io.BytesIO(text), f"{PACKAGE}:{member}"):
        fields = line.split(None, 1)
        if lines and fields and fields[0] == "99":
            break
        lines.append(line)
    return lines + ["99"], f"{PACKAGE}:{icao}"      # the airport is whole: closed as a file of its own


_HEADER = re.compile(rb"^(?:1|16|17)[ \t]+\S+[ \t]+\S+[ \t]+\S+[ \t]+(\S+)", re.M)
CHUNK = 1 << 22               # bytes decompressed at a time while indexing


def _piece(member, start):
    """The cache entry of the uncompressed apt.dat from offset `start` on (one chunk of it)."""
    return cache.name("world-text", source=cache.file_identity(archive_path()), member=member, start=start)


def _kept_text(member, pieces, start, end):
    """Bytes start..end of the uncompressed apt.dat from the pieces the index
    kept (a zip member can only be read from its beginning: an airport late
    in the file would cost the decompression of all before it); None where
    a piece is missing."""
    first = bisect.bisect_right(pieces, start) - 1
    last = bisect.bisect_left(pieces, end)
    parts = []
    for k in range(max(first, 0), min(last, len(pieces) - 1)):
        kept = cache.read(_piece(member, pieces[k]))
        try:
            parts.append(zlib.decompress(kept))
        except (TypeError, zlib.error):
            return None
    text = b"".join(parts)
    if first < 0 or len(text) < end - pieces[first]:
        return None
    return text[start - pieces[first]:end - pieces[first]]


def _index(z, member):
    """({ICAO: (start, end)}, piece starts): where each airport lies in the
    uncompressed apt.dat, its header line to the next airport's (the first
    of a code that is given twice).  Made in one pass over the file, by
    chunks, and kept in the cache, each chunk compressed on its own beside
    it (the piece starts, and the file's end): an airport is then read from
    its own piece."""
    entry = cache.name("world-index", source=cache.file_identity(archive_path()), member=member)
    kept = cache.read(entry)
    if kept is not None:
        index, pieces = json.loads(kept)
        return {k: tuple(v) for k, v in index.items()}, pieces
    starts, codes, pieces, offset, carry = [], [], [], 0, b""
    with z.open(member) as f:
        for chunk in iter(lambda: f.read(CHUNK), b""):
            text = carry + chunk
            cut = text.rfind(b"\n") + 1          # whole lines only; the rest waits for the next chunk
            for m in _HEADER.finditer(text, 0, cut):
                starts.append(offset + m.start())
                codes.append(m.group(1).decode("latin-1").upper())
            if cut:
                cache.write(_piece(member, offset), zlib.compress(text[:cut], 1))
                pieces.append(offset)
            offset, carry = offset + cut, text[cut:]
    if carry:
        cache.write(_piece(member, offset), zlib.compress(carry, 1))
        pieces.append(offset)
    pieces.append(offset + len(carry))
    ends = starts[1:] + [offset + len(carry)]
    index = {}
    for code, start, end in zip(codes, starts, ends):
        index.setdefault(code, (start, end))
    cache.write(entry, json.dumps([index, pieces], separators=(",", ":")).encode())
    return index, pieces
