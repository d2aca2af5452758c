"""Evaluated methods and operator settings from command-line text.

A *method* is a residual preset name from :data:`~dexteleop.configs.residual.RESIDUAL_PRESETS`
with optional field overrides: ``dexteleop``, ``pd:pd_kp=0.01``,
``dexteleop:lambda_tb=0,lambda_fb=0``. New presets become evaluable by name without
touching the evaluation. Global overrides (``--overrides='[lambda_tb=0]'``) apply to every
method. Values are Python literals (``0.5``, ``True``, ``(0, 0, 1)``) or bare strings.

Operator settings name :class:`OperatorImperfections` fields, with the aliases
``overclosure`` / ``noise`` / ``latency``, plus ``scale``: a factor on every imperfection
at once (noise, jitter, dropouts, latency and over-closure; 0 = a perfect operator).
"""

from __future__ import annotations

import ast
import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from dexteleop.configs.residual import RESIDUAL_PRESETS, ResidualConfig, residual_preset
from dexteleop.errors import ConfigError
from dexteleop.sim_operator.operator_imperfections import SIZE_FIELDS, OperatorImperfections

OPERATOR_ALIASES: dict[str, str] = {
    "overclosure": "over_closure",
    "noise": "fingertip_error_m",
    "latency": "latency_s",
    "share": "own_finger_share",
}
# Fields scaled by the ``scale`` operator setting (the time constants, shares and dropout
# length describe the error's shape, not its size).
_SCALED_FIELDS = SIZE_FIELDS


def parse_value(text: str) -> object:
    """A Python literal if ``text`` is one (number, bool, tuple), else the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _split_top_level(text: str, sep: str = ",") -> list[str]:
    """Split on ``sep`` outside parentheses/brackets, so tuple values survive."""
    parts, depth, cur = [], 0, []
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p for p in (s.strip() for s in parts) if p]


def parse_assignments(items: Iterable[str], prefix: str | None = None) -> dict[str, object]:
    """``["a=1", "b=x"]`` -> ``{"a": 1, "b": "x"}``; an optional ``prefix.`` is stripped."""
    out: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"setting {item!r} is not KEY=VALUE")
        if prefix and key.startswith(prefix + "."):
            key = key[len(prefix) + 1 :]
        out[key] = parse_value(value.strip())
    return out


@dataclass(frozen=True)
class MethodSpec:
    """One evaluated method: a residual preset plus overrides, labelled as given.

    Attributes:
        label: the text given on the command line (the method's name in every output).
        preset: residual preset name.
        overrides: ResidualConfig field overrides of this method.
    """

    label: str
    preset: str
    overrides: Mapping[str, object] = field(default_factory=dict)

    @classmethod
    def parse(cls, text: str) -> MethodSpec:
        """``"name"`` or ``"name:key=value,key=value"``."""
        name, _, rest = text.partition(":")
        name = name.strip()
        if name not in RESIDUAL_PRESETS:
            raise ConfigError(
                f"method {text!r}: residual preset {name!r} is unknown; valid: "
                f"{', '.join(RESIDUAL_PRESETS)} (optionally with ':key=value,...')"
            )
        overrides = parse_assignments(_split_top_level(rest), prefix="residual") if rest else {}
        spec = cls(text.strip(), name, overrides)
        spec.config()  # validate now, not in a worker
        return spec

    def config(self, global_overrides: Mapping[str, object] | None = None) -> ResidualConfig:
        """The frozen residual config: preset, then global overrides, then this method's."""
        merged = {**(global_overrides or {}), **self.overrides}
        valid = {f.name for f in dataclasses.fields(ResidualConfig)}
        unknown = sorted(set(merged) - valid)
        if unknown:
            raise ConfigError(
                f"method {self.label!r}: unknown residual field(s) {unknown}; valid: "
                f"{', '.join(sorted(valid))}"
            )
        return residual_preset(self.preset, **merged)


def operator_imperfections(
    settings: Mapping[str, object], enabled: bool = True
) -> OperatorImperfections:
    """The scripted operator's imperfections with ``settings`` applied (see module doc)."""
    base = OperatorImperfections() if enabled else OperatorImperfections.none()
    valid = {f.name for f in dataclasses.fields(OperatorImperfections)}
    changes: dict[str, float] = {}
    scale = None
    for key, value in settings.items():
        name = OPERATOR_ALIASES.get(key, key)
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise ConfigError(f"operator setting {key}={value!r}; expected a number")
        if name == "scale":
            scale = float(value)
            continue
        if name not in valid:
            raise ConfigError(
                f"operator setting {key!r} is unknown; valid: scale, "
                f"{', '.join(sorted(OPERATOR_ALIASES))}, {', '.join(sorted(valid))}"
            )
        changes[name] = int(value) if name == "max_retries" else float(value)
    if scale is not None:
        if not scale >= 0:
            raise ConfigError(f"operator scale is {scale}; expected >= 0")
        for name in _SCALED_FIELDS:
            changes.setdefault(name, getattr(base, name) * scale)
        changes["drop_probability"] = min(changes["drop_probability"], 0.5)
    return dataclasses.replace(base, **changes)


def parse_sweep(text: str) -> tuple[str, tuple[float, ...]]:
    """``"overclosure=0,0.5,1"`` -> ``("overclosure", (0.0, 0.5, 1.0))``."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip() or not values.strip():
        raise ConfigError(f"--sweep {text!r}; expected KEY=V1,V2,... e.g. overclosure=0,0.15,0.3")
    try:
        levels = tuple(float(v) for v in values.split(","))
    except ValueError:
        raise ConfigError(f"--sweep {text!r}: levels must be numbers") from None
    key = key.strip()
    operator_imperfections({key: levels[0]})  # validates the key
    return key, levels
