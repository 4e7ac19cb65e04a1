"""YAML for graph files, style files and ``--set`` values, read so that no input can hang mcflow.

A 700-byte file can otherwise ask for gigabytes (an alias "billion laughs"), a deep one for a
recursion PyYAML's composer cannot finish, and a tag for a Python object. Here:

- one loader per document, pulling *events* (``yaml.parse``'s stream, libyaml's parser when it
  is installed): the values are built from them with an explicit stack, so nothing recursive
  ever sees the document; nesting deeper than :data:`MAX_DEPTH` is refused on the event that
  opens it;
- an alias is the value its anchor built (the same object, never re-walked or copied); the size
  it stands for is counted, and a document that expands beyond :data:`MAX_VALUES` values is
  refused; a recursive alias is refused;
- only plain values are read: strings, numbers, true/false, null, lists and mappings (with
  ``<<`` merge keys); any other tag (``!!python/...``, ``!!timestamp``, ``!custom``) is refused;
- numbers are read as a person writes them (``1e12``, ``1E3``, ``.5``, ``-3``, ``+2``,
  ``1_000``, ``0x1F``), by the implicit resolvers of :class:`Loader` (a SafeLoader subclass;
  PyYAML's own resolvers are untouched); dates stay strings; ``.nan`` and ``.inf`` are read as
  floats so the checks that know the parameter can refuse them by name;
- files are read as UTF-8 (a BOM is fine), at most :data:`MAX_BYTES`; UTF-16, NUL bytes and other
  encodings get one clear line.

Errors are :class:`YamlError`: a one-line ``message``, the 1-based ``line`` where known, and
``syntax`` True for plain YAML syntax errors. Callers add the file name. Pure: stdlib and PyYAML.
"""

from __future__ import annotations

import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 1 << 20     # 1 MiB; the shipped graphs and styles are 1-3 KB each
MAX_DEPTH = 32          # nested lists/mappings; a graph needs 6 (nodes > n > params > p > keyframes > kf)
MAX_VALUES = 200_000    # scalars and collections once aliases are expanded; a graph holds ~100

_Y = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_Y + t for t in ("str", "int", "float", "bool", "null")}
_MERGE = _Y + "merge"


class YamlError(ValueError):
    """A document mcflow will not read; ``str()`` is the one-line message (no file name)."""

    def __init__(self, message: str, line: int | None = None, *, syntax: bool = False,
                 path: tuple = ()):
        super().__init__(message)
        self.message, self.line, self.syntax, self.path = message, line, syntax, path

    def __reduce__(self):
        return (type(self), (self.message, self.line), {"syntax": self.syntax, "path": self.path})


# --------------------------------------------------------------------------- resolvers
_DIGITS = r"[0-9](?:_?[0-9])*"
_INT = re.compile(rf"""^[-+]?(?:0[xX][0-9a-fA-F](?:_?[0-9a-fA-F])*|0[oO][0-7](?:_?[0-7])*
                   |0[bB][01](?:_?[01])*|{_DIGITS})$""", re.X)
_FLOAT = re.compile(rf"""^(?:[-+]?(?:{_DIGITS}\.(?:{_DIGITS})?|\.{_DIGITS})(?:[eE][-+]?[0-9]+)?
                     |[-+]?{_DIGITS}[eE][-+]?[0-9]+
                     |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)
_BOOL = re.compile(r"^(?:yes|Yes|YES|no|No|NO|true|True|TRUE|false|False|FALSE|on|On|ON|off|Off|OFF)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_TRUE = {"yes", "true", "on"}
_FALSE = {"no", "false", "off"}


def _own_resolvers(cls):
    # yaml_implicit_resolvers is set in the class body, so these touch no other loader
    cls.add_implicit_resolver(_Y + "bool", _BOOL, list("yYnNtTfFoO"))
    cls.add_implicit_resolver(_Y + "null", _NULL, ["~", "n", "N", ""])
    cls.add_implicit_resolver(_Y + "int", _INT, list("-+0123456789"))
    cls.add_implicit_resolver(_Y + "float", _FLOAT, list("-+0123456789."))
    cls.add_implicit_resolver(_MERGE, re.compile(r"^<<$"), ["<"])
    return cls


@_own_resolvers
class PureLoader(yaml.SafeLoader):
    """SafeLoader with mcflow's implicit resolvers (YAML 1.1's, less dates, octal ``010`` and
    sexagesimal ``1:30``, plus numbers as people write them). Only its parser and resolver are
    used: values are built by :func:`load`."""

    yaml_implicit_resolvers: dict = {}


if getattr(yaml, "__with_libyaml__", False):
    @_own_resolvers
    class Loader(yaml.CSafeLoader):
        """:class:`PureLoader` on libyaml's parser (about 20 times faster)."""

        yaml_implicit_resolvers: dict = {}
else:  # pragma: no cover - PyYAML built without libyaml
    Loader = PureLoader


def _shown_tag(tag: str) -> str:
    return "!!" + tag[len(_Y):] if tag.startswith(_Y) else tag


def _scalar(tag: str, text: str, line: int) -> Any:
    if tag == _Y + "str":
        return text
    if tag in (_Y + "int", _Y + "float") and len(text) > 100:
        raise YamlError(f"the number {text[:20]}... has {len(text)} characters; write at most 100", line)
    try:
        if tag == _Y + "int" and _INT.match(text):
            body = text.lstrip("+-")
            return int(text, 0 if body[:2].lower() in ("0x", "0o", "0b") else 10)
        if tag == _Y + "float" and _INT.match(text):   # an explicit !!float 3
            return float(_scalar(_Y + "int", text, line))
        if tag == _Y + "float" and _FLOAT.match(text):
            low = text.lower()
            if low.endswith((".inf", ".nan")):
                return float(low.replace(".", ""))
            return float(text.replace("_", ""))
    except ValueError:
        pass
    if tag == _Y + "bool" and text.lower() in _TRUE | _FALSE:
        return text.lower() in _TRUE
    if tag == _Y + "null" and _NULL.match(text):
        return None
    raise YamlError(f"{text[:40]!r} is not a valid {_shown_tag(tag)}", line)


# --------------------------------------------------------------------------- building values
@dataclass
class _Open:
    """A list or mapping whose events are still arriving."""

    value: Any
    path: tuple
    anchor: str | None
    line: int
    size: int = 1
    depth: int = 1
    key: Any = None
    key_line: int = 0
    has_key: bool = False
    merge_key: bool = False
    merges: list = field(default_factory=list)
    seen: dict = field(default_factory=dict)   # explicit key -> its line


@dataclass(frozen=True)
class Doc:
    """A loaded document: its value and the 1-based line of each path reached without an alias
    (a mapping entry's path is keyed by its key's line; see :func:`line_of`)."""

    data: Any
    lines: dict


def line_of(lines: dict, path, default: int | None = None) -> int | None:
    """The line of ``path`` (a tuple of keys and indices), or of its nearest recorded parent."""
    path = tuple(path)
    while path:
        if path in lines:
            return lines[path]
        path = path[:-1]
    return default if default is not None else lines.get(())


class _Builder:
    def __init__(self, loader):
        self.loader = loader
        self.stack: list[_Open] = []
        self.anchors: dict[str, tuple[Any, int, int]] = {}   # name -> (value, size, depth)
        self.open_anchors: set[str] = set()
        self.lines: dict = {}
        self.count = 0
        self.root: Any = None
        self.done = False

    def run(self) -> Doc:
        ev = yaml.events
        while True:
            e = self.loader.get_event()
            line = e.start_mark.line + 1
            if isinstance(e, ev.StreamEndEvent):
                return Doc(self.root, self.lines)
            if isinstance(e, ev.DocumentStartEvent) and self.done:
                raise YamlError("the file holds more than one YAML document (a second '---'); keep one", line)
            if isinstance(e, ev.DocumentEndEvent):
                self.done = True
            elif isinstance(e, ev.AliasEvent):
                self._alias(e.anchor, line)
            elif isinstance(e, ev.ScalarEvent):
                self._scalar(e, line)
            elif isinstance(e, (ev.SequenceStartEvent, ev.MappingStartEvent)):
                self._start(e, line)
            elif isinstance(e, (ev.SequenceEndEvent, ev.MappingEndEvent)):
                self._end()

    # -- events
    def _tag(self, e, kind: str, line: int) -> str:
        tag = e.tag
        if tag is None or tag == "!":
            node = {"scalar": yaml.ScalarNode, "seq": yaml.SequenceNode, "map": yaml.MappingNode}[kind]
            return self.loader.resolve(node, getattr(e, "value", None), e.implicit)
        allowed = _SCALAR_TAGS if kind == "scalar" else {_Y + kind}
        if tag not in allowed:
            raise YamlError(f"unsupported YAML tag '{_shown_tag(tag)}'; mcflow reads plain values only "
                            "(numbers, text, true/false, lists, mappings): remove the tag", line)
        return tag

    def _scalar(self, e, line: int) -> None:
        tag = self._tag(e, "scalar", line)
        top = self.stack[-1] if self.stack else None
        if tag == _MERGE:
            if top is not None and isinstance(top.value, dict) and not top.has_key:
                top.merge_key = True
                self._add("<<", 1, 0, line)
                return
            tag = _Y + "str"
        self._add(_scalar(tag, e.value, line), 1, 0, line, e.anchor)

    def _alias(self, name: str, line: int) -> None:
        if name in self.open_anchors:
            raise YamlError(f"alias '*{name}' refers to a list or mapping that holds it; "
                            "a YAML alias may not contain itself", line)
        if name not in self.anchors:
            raise YamlError(f"alias '*{name}' has no anchor '&{name}' before it", line)
        value, size, depth = self.anchors[name]
        self._add(value, size, depth, line, alias=name)

    def _start(self, e, line: int) -> None:
        seq = isinstance(e, yaml.events.SequenceStartEvent)
        self._tag(e, "seq" if seq else "map", line)
        top = self.stack[-1] if self.stack else None
        if top is not None and isinstance(top.value, dict) and not top.has_key:
            raise YamlError("a mapping key must be a plain value, not a list or mapping", line)
        if len(self.stack) >= MAX_DEPTH:
            raise YamlError(f"lists and mappings nest more than {MAX_DEPTH} levels deep here; "
                            "flatten the structure", line)
        self._count(1, line)
        path = self._child_path(top) if top is not None else ()
        if e.anchor is not None:
            self.open_anchors.add(e.anchor)
        self.stack.append(_Open([] if seq else {}, path, e.anchor, line))

    def _end(self) -> None:
        o = self.stack.pop()
        if o.merges:
            merged: dict = {}
            for source, line in o.merges:
                for k, v in source.items():
                    merged.setdefault(k, v)
                    self.lines.setdefault(o.path + (k,), line)
            merged.update(o.value)
            o.value = merged
        if o.anchor is not None:
            self.open_anchors.discard(o.anchor)
            self.anchors[o.anchor] = (o.value, o.size, o.depth)
        self._place(o.value, o.size, o.depth, o.line)

    # -- placing a finished value in its parent
    def _count(self, n: int, line: int, alias: str | None = None) -> None:
        self.count += n
        if self.count > MAX_VALUES:
            if alias:
                raise YamlError(f"the document expands to more than {MAX_VALUES} values (alias "
                                f"'*{alias}' stands for {n}); is an alias repeating a large part of it?", line)
            raise YamlError(f"the document holds more than {MAX_VALUES} values; a graph or style "
                            "needs far fewer (is it the right file?)", line)

    def _child_path(self, top: _Open) -> tuple:
        return top.path + ((top.key,) if isinstance(top.value, dict) else (len(top.value),))

    def _add(self, value, size: int, depth: int, line: int, anchor: str | None = None,
             alias: str | None = None) -> None:
        self._count(size, line, alias)
        if anchor is not None:
            self.anchors[anchor] = (value, size, depth)
        self._place(value, size, depth, line, alias=alias)

    def _place(self, value, size: int, depth: int, line: int, *, alias: str | None = None) -> None:
        if not self.stack:
            self.root = value
            self.lines[()] = line
            return
        top = self.stack[-1]
        if len(self.stack) + depth > MAX_DEPTH:
            raise YamlError(f"alias '*{alias}' nests lists and mappings more than {MAX_DEPTH} levels "
                            "deep; flatten the structure", line)
        top.size += size
        top.depth = max(top.depth, depth + 1)
        if isinstance(top.value, list):
            self.lines[top.path + (len(top.value),)] = line
            top.value.append(value)
            return
        if not top.has_key:
            if isinstance(value, (list, dict)):
                raise YamlError("a mapping key must be a plain value, not a list or mapping", line)
            top.key, top.key_line, top.has_key = value, line, True
            return
        key, top.has_key = top.key, False
        if top.merge_key:
            top.merge_key = False
            sources = value if isinstance(value, list) else [value]
            if not sources or not all(isinstance(s, dict) for s in sources):
                raise YamlError("a merge key '<<' needs a mapping (or a list of mappings), "
                                "e.g. <<: *defaults", top.key_line)
            top.merges.extend((s, top.key_line) for s in sources)
            return
        if key in top.seen:
            shown = key[:60] + "..." if isinstance(key, str) and len(key) > 60 else key
            raise YamlError(f"{shown!r} is given twice (also on line {top.seen[key]}); keep one",
                            top.key_line, path=top.path + (key,))
        top.seen[key] = top.key_line
        top.value[key] = value
        self.lines[top.path + (key,)] = top.key_line


def load(text: str, *, loader: type = Loader) -> Doc:
    """Read one YAML document into a :class:`Doc` (``data`` is None for an empty one).

    ``loader`` is :class:`Loader` (libyaml's parser where available) or :class:`PureLoader`.
    Raises :class:`YamlError` for anything the module docstring says is refused.
    """
    if len(text) > MAX_BYTES:
        raise YamlError(f"the text is {len(text) / 1e6:.1f} MB; mcflow reads at most "
                        f"{MAX_BYTES / 1e6:.1f} MB of YAML")
    reader = None
    try:
        reader = loader(text)
        return _Builder(reader).run()
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        problem = ((e.problem or e.context or "syntax error").strip().splitlines() or ["syntax error"])[0]
        if "nesting depth" in problem:   # libyaml's own limit, met while it scans ahead
            raise YamlError(f"lists and mappings nest more than {MAX_DEPTH} levels deep here; "
                            "flatten the structure", mark.line + 1 if mark else None) from None
        raise YamlError(f"not valid YAML: {problem}", mark.line + 1 if mark else None, syntax=True) from None
    except yaml.reader.ReaderError as e:
        line = text[:e.position].count("\n") + 1 if isinstance(e.position, int) else None
        ch = e.character if isinstance(e.character, int) else ord(str(e.character)[:1] or "?")
        raise YamlError(f"not valid YAML: the control character U+{ch:04X} is not allowed; remove it",
                        line, syntax=True) from None
    except UnicodeError:   # lone surrogates, e.g. from undecodable command-line bytes
        raise YamlError("the text is not valid Unicode (undecodable bytes?); write it as UTF-8",
                        syntax=True) from None
    except yaml.YAMLError as e:
        raise YamlError(f"not valid YAML: {str(e).splitlines()[0] if str(e) else type(e).__name__}",
                        syntax=True) from None
    finally:
        if reader is not None:
            reader.dispose()


# --------------------------------------------------------------------------- files
def read_text(path: str | Path, what: str = "file") -> str:
    """The text of a YAML file, refused in one line if it is missing, not a file, over
    :data:`MAX_BYTES`, or not UTF-8 (a UTF-8 BOM is dropped).

    ``what`` names the file in messages (``"graph file"``, ``"style file"``).
    """
    p = Path(path)
    try:
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            raise YamlError(f"the {what} is a folder; give the path of a .yaml file")
        if not stat.S_ISREG(st.st_mode):   # a FIFO or device would block or never end
            raise YamlError(f"the {what} is not a regular file")
        if st.st_size > MAX_BYTES:
            raise YamlError(f"the {what} is {st.st_size / 1e6:.1f} MB; mcflow reads at most "
                            f"{MAX_BYTES / 1e6:.1f} MB of YAML (is it the right file?)")
        with p.open("rb") as f:
            data = f.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise YamlError(f"{what} not found; check the path") from None
    except PermissionError:
        raise YamlError(f"cannot read the {what}: permission denied") from None
    except OSError as e:
        raise YamlError(f"cannot read the {what}: {e.strerror or e}") from None
    if len(data) > MAX_BYTES:
        raise YamlError(f"the {what} is over {MAX_BYTES / 1e6:.1f} MB; mcflow reads at most that much YAML")
    return decode(data, what)


def decode(data: bytes, what: str = "file") -> str:
    """UTF-8 bytes -> text, with one clear line for UTF-16/32, NUL bytes and other encodings."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe\xff")):
        raise YamlError(f"the {what} is UTF-16 or UTF-32 text; save it as UTF-8")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    nul = data.find(b"\x00")
    if nul >= 0:
        head = data[:400]
        if any(half and half.count(0) >= 0.3 * len(half) for half in (head[0::2], head[1::2])):
            raise YamlError(f"the {what} looks like UTF-16 text; save it as UTF-8")
        raise YamlError(f"the {what} holds a NUL byte, so it is not a text file",
                        data[:nul].count(b"\n") + 1)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise YamlError(f"the {what} is not UTF-8 text (byte 0x{data[e.start]:02x}); save it as UTF-8",
                        data[:e.start].count(b"\n") + 1) from None
