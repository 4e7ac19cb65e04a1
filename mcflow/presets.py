"""Style presets: YAML files of style sections, found by name in ``styles/`` or by path.

A preset may name another with ``base:``; it is deep-merged over it (cycles are errors).
Errors carry the file and line.  Pure: stdlib and PyYAML only.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from mcflow.resources import data_dir
from mcflow.style import StyleError, _check_value, _sections, _suggest, merge


def preset_names() -> list[str]:
    """Names of the style presets shipped in ``styles/`` (file stems, sorted)."""
    return sorted(p.stem for p in data_dir("styles").glob("*.yaml"))


def _find(ref: str, relative_to: Path | None) -> Path:
    if not ref.endswith((".yaml", ".yml")) and "/" not in ref and "\\" not in ref:
        path = data_dir("styles") / f"{ref}.yaml"
        if not path.is_file():
            names = preset_names()
            raise StyleError(f"no style preset named {ref!r}{_suggest(ref, names)}; presets are: "
                             f"{', '.join(names)} (or give the path of a .yaml file)")
        return path
    path = Path(ref).expanduser()
    if not path.is_absolute() and relative_to is not None:
        base = Path(relative_to)
        path = (base.parent if base.is_file() else base) / path
    if not path.is_file():
        hint = ""
        if Path(ref).stem in preset_names():
            hint = f"; for the preset write {Path(ref).stem!r} without folder or suffix"
        raise StyleError(f"style file {str(path)!r} not found{hint}")
    return path


def _line_of(node, keys) -> int | None:
    """1-based line of the YAML node reached through ``keys`` (mapping keys or list indices)."""
    line = None
    for key in keys:
        if isinstance(node, yaml.MappingNode):
            match = [(k, v) for k, v in node.value if k.value == str(key)]
            if not match:
                break
            knode, node = match[-1]
            line = knode.start_mark.line + 1
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
            line = node.start_mark.line + 1
        else:
            break
    return line


def _at(err: StyleError, file: Path, line: int | None) -> StyleError:
    if err.file is None:
        err.file, err.line = str(file), line
    return err


def _read(path: Path) -> tuple[dict, yaml.Node | None]:
    try:
        text = path.read_text(encoding="utf-8")
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except OSError as e:
        raise _at(StyleError(f"cannot read style file: {e.strerror}"), path, None) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e)
        raise _at(StyleError(f"not valid YAML: {problem}"), path,
                  mark.line + 1 if mark else None) from None
    if data is None:
        return {}, node
    if not isinstance(data, dict):
        raise _at(StyleError("a style file must be a mapping of sections, like "
                             "'streak: {width: 4}'"), path, 1)
    # PyYAML keeps the last of duplicated keys silently; a style edit would then be ignored.
    for mapping in [node] + [v for _, v in node.value if isinstance(v, yaml.MappingNode)]:
        seen: dict[str, int] = {}
        for k, _ in mapping.value:
            if not isinstance(k, yaml.ScalarNode):
                continue
            if k.value in seen:
                raise _at(StyleError(f"{k.value!r} is given twice (also on line {seen[k.value]});"
                                     " keep one"), path, k.start_mark.line + 1)
            seen[k.value] = k.start_mark.line + 1
    return data, node


def _load(ref: str, relative_to: Path | None, chain: tuple[Path, ...]) -> dict:
    path = _find(ref, relative_to)
    key = path.resolve()
    if key in chain:
        names = " -> ".join(p.name for p in chain[chain.index(key):] + (key,))
        raise StyleError(f"style files inherit in a cycle ({names}); remove one of the base: lines")
    data, node = _read(path)
    has_base, base_ref = "base" in data, data.pop("base", None)
    try:
        style = {s: dict(params) for s, params in _sections(data, "style file")}
        for section, params in style.items():
            for p, v in params.items():
                if not isinstance(p, str):
                    raise StyleError(f"parameter name {p!r} must be a word", str(section))
                try:
                    _check_value(v, f"{section}.{p}")
                except StyleError as e:
                    keys = [section, p] + ([e.item] if e.item is not None else [])
                    raise _at(e, path, _line_of(node, keys)) from None
    except StyleError as e:
        raise _at(e, path, _line_of(node, [e.path.split(".")[0]] if e.path else [])) from None
    if not has_base:
        return style
    try:
        if not isinstance(base_ref, str) or not base_ref:
            raise StyleError(f"base: must name a preset or a .yaml file, got {base_ref!r}")
        base = _load(base_ref, path.parent, chain + (key,))
    except StyleError as e:
        raise _at(e, path, _line_of(node, ["base"])) from None
    return merge(base, style)


def load_style(ref: str, *, relative_to: Path | None = None) -> dict:
    """Load a style: a preset name (``"streaks"``) or the path of a YAML file.

    Parameters
    ----------
    ref : str
        A bare name is a preset in ``styles/``; anything ending in ``.yaml``/``.yml`` or holding
        a slash is a file path.
    relative_to : pathlib.Path, optional
        Folder (or a file, whose folder is used) that a relative path is taken from; the current
        directory when None. A file's own ``base:`` is taken relative to that file.

    Returns
    -------
    dict
        ``{section: {param: value}}``, the ``base:`` chain deep-merged beneath the file's own
        sections. Keyframes are checked; types are checked later by :func:`validate`.
    """
    return _load(ref, relative_to, ())
