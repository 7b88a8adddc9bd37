"""Reading, writing, overriding and describing a :class:`~drillvib.params.Config`.

This is the edge where units are converted: everywhere else the values are SI.

* :func:`to_dict` / :func:`from_dict` -- a nested plain dict that mirrors the
  parameter groups; ``string.sections`` is a list of tables, from the bit up.
* :func:`load` / :func:`dumps` / :func:`save` -- TOML.  The writer is written by
  hand (no extra dependency); it writes every parameter of every group with a
  comment giving its unit and description, and floats with :func:`repr`, so
  ``load(save(cfg)) == cfg`` exactly.
* :func:`override` -- a new validated config with dotted-path fields replaced
  (``"operation.rotary_speed"``, ``"string.sections.0.length"``).
* :func:`describe` -- (path, value, unit, doc, source) of every parameter.
* :func:`preset` -- named configurations; ``"paper"`` is ``Config()``.

A value may be given as a string with a unit, e.g. ``"8 in"``, ``"100 kN"``,
``"55 rpm"`` or ``"7.8 g/cm^3"``; it is converted with pint to the SI unit in
the field's metadata.  Plain numbers are SI.  pint treats the radian as
dimensionless; here the angle is checked as if it were a dimension, so
``"1 Hz"`` is refused for a field in rad/s (it would silently be 1 rad/s) and
``"55 rpm"`` is refused for a field in Hz.

Every error is a one-line :class:`~drillvib.params.ConfigError` that names the
field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import re
import tomllib
import typing
from collections.abc import Iterable, Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

from drillvib.config.schema import Config, ConfigError, Section, StringGeometry

__all__ = [
    "Parameter",
    "to_dict",
    "from_dict",
    "load",
    "loads",
    "dumps",
    "save",
    "override",
    "describe",
    "preset",
    "preset_names",
    "convert",
]

_SECTIONS_PATH = "string.sections"


# --------------------------------------------------------------------------- schema


class _Field(NamedTuple):
    name: str
    kind: str  # "float", "int", "bool", "str" (free text or one of meta["choices"])
    meta: dict[str, Any]


@cache
def _groups() -> dict[str, type]:
    """Group name -> dataclass, in the order of :class:`Config`'s fields."""
    hints = typing.get_type_hints(Config)
    return {f.name: hints[f.name] for f in dataclasses.fields(Config)}


@cache
def _schema(cls: type) -> tuple[_Field, ...]:
    """The leaf fields of a group (or of :class:`Section`) with their kind."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        t = hints[f.name]
        if t is bool:
            kind = "bool"
        elif t is int:
            kind = "int"
        elif t is float:
            kind = "float"
        elif t is str:
            kind = "str"
        elif cls is StringGeometry and f.name == "sections":
            continue  # handled on its own: a list of Section tables
        else:  # a new kind of field in params.py: teach this module about it
            raise TypeError(f"drillvib.config: {cls.__name__}.{f.name} has type {t!r}, which it cannot read or write")
        out.append(_Field(f.name, kind, dict(f.metadata)))
    return tuple(out)


def _known(names: Iterable[str]) -> str:
    return ", ".join(names)


def _unknown(path: str, key: Any, names: list[str]) -> ConfigError:
    key = str(key)
    full = f"{path}.{key}" if path else key
    msg = f"unknown key {full!s} (known: {_known(names)})"
    close = difflib.get_close_matches(key, names, n=1)
    if close:
        msg += f"; did you mean {close[0]!r}?"
    return ConfigError(_one_line(msg))


def _one_line(msg: str) -> str:
    return " ".join(msg.splitlines())


# --------------------------------------------------------------------------- units

_UREG: Any = None

_NUMBER = re.compile(
    r"^\s*([+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?))\s*(.*?)\s*$",
    re.IGNORECASE,
)


def _ureg() -> Any:
    """The module's one pint UnitRegistry, created on first use."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


@cache
def _target(unit: str) -> tuple[Any, int]:
    """pint unit of a metadata unit string and its power of the radian."""
    ureg = _ureg()
    u = ureg.parse_units(unit)
    _, root = ureg.get_root_units(u)
    return u, _radian_power(root)


def _radian_power(units: Any) -> float:
    return dict(units._units).get("radian", 0)


def convert(path: str, value: Any, unit: str) -> float:
    """Convert a string with a unit, e.g. ``"8 in"``, to a float in ``unit`` (SI).

    ``path`` only names the field in the error message.
    """
    expected = f"a number in {unit} or a string with a unit convertible to {unit}"
    ureg = _ureg()
    if _is_quantity(value):
        try:  # possibly from another registry: rebuild it in ours
            q = value if isinstance(value, ureg.Quantity) else ureg.Quantity(value.magnitude, str(value.units))
        except Exception as exc:
            raise ConfigError(_one_line(f"{path} = {_show(value)}: {exc}; must be {expected}")) from None
    elif not isinstance(value, str):
        raise ConfigError(_one_line(f"{path} = {_show(value)}: must be {expected}"))
    else:
        m = _NUMBER.match(value)
        if m is None:
            raise ConfigError(_one_line(f"{path} = {value!r}: not a number with a unit; must be {expected}"))
        mag_text, unit_text = m.groups()
        if not unit_text:
            raise ConfigError(
                _one_line(
                    f"{path} = {value!r}: a string needs a unit (e.g. '{mag_text} {unit}'); write a plain number for SI"
                )
            )
        try:
            u = ureg.parse_expression(unit_text)
        except Exception as exc:  # pint raises many kinds (UndefinedUnitError, TokenError, AssertionError, ...)
            raise ConfigError(
                _one_line(f"{path} = {value!r}: unknown unit {unit_text!r} ({type(exc).__name__}); must be {expected}")
            ) from None
        if not isinstance(u, ureg.Quantity) or u.magnitude != 1:
            raise ConfigError(_one_line(f"{path} = {value!r}: {unit_text!r} is not a unit; must be {expected}"))
        try:
            q = ureg.Quantity(float(mag_text), u.units)
        except Exception as exc:
            raise ConfigError(_one_line(f"{path} = {value!r}: {exc}; must be {expected}")) from None
    target, rad = _target(unit)
    try:
        if q.dimensionality != target.dimensionality:
            raise ConfigError(
                _one_line(
                    f"{path} = {_show(value)}: wrong unit, {q.units:~} is {q.dimensionality} "
                    f"but the field is in {unit} ({target.dimensionality})"
                )
            )
        _, root = ureg.get_root_units(q.units)
        if _radian_power(root) != rad:
            raise ConfigError(
                _one_line(
                    f"{path} = {_show(value)}: wrong unit, {q.units:~} has angle^{_radian_power(root):g} "
                    f"but the field is in {unit} (angle^{rad:g}); write the angle explicitly (rad, deg, revolution, rpm)"
                )
            )
        out = float(q.to(target).magnitude)
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(_one_line(f"{path} = {_show(value)}: cannot convert to {unit} ({exc})")) from None
    return out


def _is_quantity(value: Any) -> bool:
    return hasattr(value, "magnitude") and hasattr(value, "units") and hasattr(value, "dimensionality")


def _show(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    return _one_line(str(value))


# --------------------------------------------------------------------------- values


def _coerce(path: str, value: Any, f: _Field) -> Any:
    """Check the type of one leaf value and convert unit strings to SI."""
    meta, kind = f.meta, f.kind
    unit = meta.get("unit", "")
    if kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{path} = {_show(value)}: must be true or false")
        return value
    if kind == "str":
        if not isinstance(value, str):
            allowed = meta.get("choices")
            what = "one of " + ", ".join(repr(c) for c in allowed) if allowed else "a string"
            raise ConfigError(f"{path} = {_show(value)}: must be {what}")
        return value  # choices are checked by params.py
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ConfigError(f"{path} = {_show(value)}: must be an integer")
        return int(value)
    # float
    if isinstance(value, bool):
        raise ConfigError(f"{path} = {_show(value)}: must be a number in {unit}, not a boolean")
    if isinstance(value, str) or _is_quantity(value):
        if unit in ("", "1"):
            raise ConfigError(
                f"{path} = {_show(value)}: a dimensionless field takes a plain number, not a string with a unit"
            )
        x = convert(path, value, unit)
    elif isinstance(value, numbers.Real):
        try:
            x = float(value)
        except OverflowError:
            raise ConfigError(f"{path} = {_show(value)}: must be a finite number") from None
    else:
        raise ConfigError(f"{path} = {_show(value)}: must be a number in {unit}")
    if not math.isfinite(x):
        raise ConfigError(
            f"{path} = {_show(value)}: must be a finite number" + (f" in {unit}" if unit not in ("", "1") else "")
        )
    return x


def _table(path: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{path} = {_show(value)}: must be a table of parameters")
    return value


def _build(cls: type, path: str, data: Mapping[str, Any], error_path: str | None = None) -> Any:
    schema = _schema(cls)
    by_name = {f.name: f for f in schema}
    kwargs = {}
    for key, value in data.items():
        f = by_name.get(key)
        if f is None:
            raise _unknown(path, key, list(by_name))
        kwargs[key] = _coerce(f"{path}.{key}", value, f)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if error_path is None:
            raise
        # Section's own checks name "string.sections[?]": give the real index.
        raise ConfigError(str(exc).replace(error_path, path)) from None


def _build_sections(value: Any) -> tuple[Section, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable) or isinstance(value, Mapping):
        raise ConfigError(f"{_SECTIONS_PATH} = {_show(value)}: must be a list of tables ([[string.sections]])")
    out = []
    for i, item in enumerate(value):
        path = f"{_SECTIONS_PATH}[{i}]"
        if isinstance(item, Section):
            item = _section_dict(item)
        out.append(_build(Section, path, _table(path, item), error_path=getattr(Section, "_path", None)))
    return tuple(out)


# --------------------------------------------------------------------------- dicts


def _section_dict(sec: Section) -> dict[str, Any]:
    return {f.name: getattr(sec, f.name) for f in _schema(Section)}


def to_dict(cfg: Config) -> dict[str, Any]:
    """The config as a nested plain dict ``{group: {key: value}}`` of SI values.

    ``d["string"]["sections"]`` is a list of dicts, one per section from the bit up.
    """
    out: dict[str, Any] = {}
    for name, cls in _groups().items():
        group = getattr(cfg, name)
        if cls is StringGeometry:
            out[name] = {"sections": [_section_dict(s) for s in group.sections]}
        else:
            out[name] = {f.name: getattr(group, f.name) for f in _schema(cls)}
    return out


def from_dict(d: Mapping[str, Any]) -> Config:
    """A validated :class:`Config` from a nested dict (as :func:`to_dict` or TOML gives).

    Missing groups and keys take their defaults (``Config()``, the paper preset);
    a section table that lacks keys takes them from ``Section()``.  Values are SI
    numbers or strings with units.
    """
    d = _table("config", d)
    groups = _groups()
    kwargs: dict[str, Any] = {}
    for name, value in d.items():
        cls = groups.get(name)
        if cls is None:
            raise _unknown("", name, list(groups))
        table = _table(name, value)
        if cls is StringGeometry:
            for key in table:
                if key != "sections":
                    raise _unknown(name, key, ["sections"])
            if "sections" in table:
                kwargs[name] = StringGeometry(sections=_build_sections(table["sections"]))
            else:
                kwargs[name] = StringGeometry()
        else:
            kwargs[name] = _build(cls, name, table)
    return Config(**kwargs)


# --------------------------------------------------------------------------- TOML


def loads(text: str) -> Config:
    """A validated :class:`Config` from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(_one_line(f"invalid TOML: {exc}")) from None
    return from_dict(data)


def load(path: str | Path) -> Config:
    """A validated :class:`Config` from a TOML file."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(_one_line(f"cannot read config file {str(path)!r}: {exc.strerror or exc}")) from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(_one_line(f"{path}: invalid TOML: {exc}")) from None
    return from_dict(data)


def _toml_str(s: str) -> str:
    """A TOML basic string."""
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ch == "\r":
            out.append("\\r")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        elif 0xD800 <= o <= 0xDFFF:
            raise ConfigError(f"string value {s!r}: contains a lone surrogate, which TOML cannot hold")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):  # cannot come from a validated config
            raise ConfigError(f"value {value!r}: not finite")
        return repr(value)  # shortest string that round-trips bit-exactly
    if isinstance(value, str):
        return _toml_str(value)
    raise ConfigError(f"value {value!r}: cannot be written to TOML")


def _comment(f: _Field) -> str:
    meta = f.meta
    unit = meta.get("unit", "")
    parts = []
    if f.kind == "bool":
        parts.append("[true/false]")
    elif unit:
        parts.append(f"[{unit}]")
    parts.append(meta.get("doc", ""))
    extra = []
    if meta.get("source"):
        extra.append(f"source: {meta['source']}")
    if meta.get("choices"):
        extra.append("one of " + ", ".join(repr(c) for c in meta["choices"]))
    else:
        rng = [
            f"{op} {meta[k]:g}"
            for k, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))
            if meta.get(k) is not None
        ]
        if meta.get("integer"):
            extra.append("allowed: integer" + (" " + " and ".join(rng) if rng else ""))
        elif rng:
            extra.append("allowed: " + " and ".join(rng))
    text = " ".join(p for p in parts if p)
    if extra:
        text += " (" + "; ".join(extra) + ")"
    return _one_line(text)


def _doc_line(cls: type) -> str:
    doc = (cls.__doc__ or "").strip().splitlines()
    return doc[0] if doc else ""


def _key_lines(obj: Any, schema: tuple[_Field, ...]) -> list[str]:
    return [f"{f.name} = {_toml_value(getattr(obj, f.name))}  # {_comment(f)}" for f in schema]


def dumps(cfg: Config) -> str:
    """The complete config as TOML: every parameter, each with its unit and description."""
    lines = [
        "# drillvib configuration. Values are SI (see the [unit] in each comment);",
        '# a value may also be a string with a unit, e.g. "8 in", "100 kN", "55 rpm".',
    ]
    for name, cls in _groups().items():
        group = getattr(cfg, name)
        lines.append("")
        lines.append(f"# {_doc_line(cls)}")
        lines.append(f"[{name}]")
        if cls is StringGeometry:
            for i, sec in enumerate(group.sections):
                lines.append("")
                lines.append(f"# {_SECTIONS_PATH}[{i}]: {_doc_line(Section)}")
                lines.append(f"[[{_SECTIONS_PATH}]]")
                lines.extend(_key_lines(sec, _schema(Section)))
        else:
            lines.extend(_key_lines(group, _schema(cls)))
    return "\n".join(lines) + "\n"


def save(cfg: Config, path: str | Path) -> None:
    """Write :func:`dumps` of ``cfg`` to ``path`` (UTF-8)."""
    Path(path).write_text(dumps(cfg), encoding="utf-8", newline="\n")


# --------------------------------------------------------------------------- override

_INDEX = re.compile(r"\[(-?\d+)\]")


def _split(path: str) -> list[str]:
    return [p for p in _INDEX.sub(r".\1", path).split(".")]


def override(cfg: Config, changes: Mapping[str, Any] | None = None, /, **dotted: Any) -> Config:
    """A new validated config with the fields at dotted paths replaced.

    ``override(cfg, {"operation.rotary_speed": "55 rpm", "model.kind": "axial-lateral"})``,
    ``override(cfg, **{"solver.duration": 5.0})`` or, with ``__`` for the dots,
    ``override(cfg, solver__duration=5.0)``.  A section's field is
    ``"string.sections.0.length"`` (or ``"string.sections[0].length"``);
    ``"string.sections.1"`` replaces one section (a table; missing keys from
    ``Section()``), ``"string.sections"`` the whole list, and a group name with a
    table merges it into that group.  Values may be unit strings.  Changes apply
    in order; the result is validated as a whole.
    """
    items: list[tuple[Any, Any]] = list((changes or {}).items())
    items += [(k.replace("__", "."), v) for k, v in dotted.items()]
    d = to_dict(cfg)
    groups = _groups()
    section_keys = [f.name for f in _schema(Section)]
    for path, value in items:
        if not isinstance(path, str) or not path:
            raise ConfigError(f"override key {path!r}: must be a dotted path such as 'operation.rotary_speed'")
        parts = _split(path)
        group = parts[0]
        if group not in groups:
            raise _unknown("", group, list(groups))
        if groups[group] is StringGeometry:
            if len(parts) == 1:
                value = _table(group, value)
                for key in value:
                    if key != "sections":
                        raise _unknown(group, key, ["sections"])
                if "sections" not in value:
                    continue
                parts, value = [group, "sections"], value["sections"]
            if parts[1] != "sections":
                raise _unknown(group, parts[1], ["sections"])
            if len(parts) == 2:  # the whole list: validate now, keep complete tables
                d[group]["sections"] = [_section_dict(s) for s in _build_sections(value)]
                continue
            sections = d[group]["sections"]
            idx, n = parts[2], len(sections)
            if not re.fullmatch(r"\d+", idx) or int(idx) >= n:
                raise ConfigError(
                    f"{path}: {_SECTIONS_PATH} index {idx!r} out of range (the string has {n} sections: 0..{n - 1})"
                )
            where = f"{_SECTIONS_PATH}[{idx}]"
            if len(parts) == 3:  # one whole section
                if isinstance(value, Section):
                    value = _section_dict(value)
                sections[int(idx)] = dict(_table(where, value))
                continue
            target, rest, known = sections[int(idx)], parts[3:], section_keys
        else:
            known = [f.name for f in _schema(groups[group])]
            if len(parts) == 1:
                for key, v in _table(group, value).items():
                    if key not in known:
                        raise _unknown(group, key, known)
                    d[group][key] = v
                continue
            target, rest, where = d[group], parts[1:], group
        key = rest[0]
        if key not in known:
            raise _unknown(where, key, known)
        if len(rest) > 1:
            raise ConfigError(f"{path}: {where}.{key} is a parameter, not a table")
        target[key] = value
    return from_dict(d)


# --------------------------------------------------------------------------- describe


class Parameter(NamedTuple):
    """One parameter as :func:`describe` lists it."""

    path: str
    value: Any
    unit: str
    doc: str
    source: str


def _describe_obj(prefix: str, obj: Any, schema: tuple[_Field, ...]) -> list[Parameter]:
    return [
        Parameter(
            f"{prefix}.{f.name}",
            getattr(obj, f.name),
            f.meta.get("unit", ""),
            f.meta.get("doc", ""),
            f.meta.get("source", ""),
        )
        for f in schema
    ]


def describe(cfg: Config) -> list[Parameter]:
    """(dotted path, SI value, unit, doc, source) of every parameter, in file order.

    Section paths are ``string.sections.<i>.<field>``, which :func:`override` accepts.
    """
    out: list[Parameter] = []
    for name, cls in _groups().items():
        group = getattr(cfg, name)
        if cls is StringGeometry:
            for i, sec in enumerate(group.sections):
                out += _describe_obj(f"{_SECTIONS_PATH}.{i}", sec, _schema(Section))
        else:
            out += _describe_obj(name, group, _schema(cls))
    return out


# --------------------------------------------------------------------------- presets

_BUILTIN_PRESETS = {"paper": Config}


def _preset_files() -> dict[str, Any]:
    try:
        folder = resources.files("drillvib.config") / "presets"
        return {p.name[: -len(".toml")]: p for p in folder.iterdir() if p.name.endswith(".toml")}
    except (FileNotFoundError, NotADirectoryError, ModuleNotFoundError):
        return {}


def preset_names() -> list[str]:
    """Names that :func:`preset` knows."""
    return sorted(set(_BUILTIN_PRESETS) | set(_preset_files()))


def preset(name: str) -> Config:
    """A named configuration.  ``"paper"`` is ``Config()``, the paper's case.

    Other names are TOML files ``drillvib/config/presets/<name>.toml``.
    """
    if name in _BUILTIN_PRESETS:
        return _BUILTIN_PRESETS[name]()
    files = _preset_files()
    if name in files:
        return loads(files[name].read_text(encoding="utf-8"))
    raise ConfigError(f"preset {name!r}: unknown (known: {_known(preset_names())})")


def _write_builtin_presets(folder: str | Path | None = None) -> list[Path]:
    """(Re)generate ``presets/<name>.toml`` of the built-in presets from :func:`dumps`."""
    folder = Path(folder) if folder is not None else Path(__file__).with_name("presets")
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in _BUILTIN_PRESETS.items():
        p = folder / f"{name}.toml"
        save(make(), p)
        written.append(p)
    return written


if __name__ == "__main__":  # python -m drillvib.config: regenerate the preset files
    for p in _write_builtin_presets():
        print(p)
