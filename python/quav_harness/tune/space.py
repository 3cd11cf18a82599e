"""The search space of ``quav-harness tune``: which gains move, over which ranges.

A :class:`Param` is one tuned number that writes one or more scenario keys (the
roll and pitch axes share their ARSMC gains, x and y share r and beta1: the
vehicle is symmetric, J_x = J_y). Ranges are log-scale for gains that act as
rates or time scales and linear for the exponents alpha, beta, nu.

The default space (:data:`DEFAULT_SPACE`) is centred, in each parameter's own
scale, on a first guess worked out from the physics (docs/tuning.md,
"Search space"); CMA-ES starts at the centre of the space, so the centre is
that guess, and the study flies it first. Table 2 values that the physics
rules out lie outside: r_x = r_y = 0.005 (a 200 s time constant), r_z = 0.1
(a 0.2 m z floor), beta_psi = 0.1 (a sign-like sig^0.1 that chatters at the
step rate), omega_psi = 0.1 (eq. (16): a 6 s yaw).

A space file (``--space FILE.toml``) replaces ranges or fixes parameters::

    [asmc.c1]
    low = 2.0
    high = 30.0
    [arsmc.yaw.nu]
    fixed = 0.8          # not tuned; written as is

and ``--bound NAME=LOW:HIGH`` / ``--fix NAME=VALUE`` do the same on the
command line. Bad bounds raise :class:`SpaceError` (a ``ValueError``) with one
line naming the parameter.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quav_harness.common.errors import InputError
from quav_harness.common.toml_files import TomlFileError, read_toml
from quav_harness.scenario.schema import Scenario, scenario_to_dict
from quav_harness.scenario.writer import dumps_toml

__all__ = [
    "SpaceError",
    "Param",
    "DEFAULT_SPACE",
    "space_names",
    "load_space",
    "apply_bound_args",
    "apply_fix_args",
    "overlay_from_values",
    "values_from_scenario",
    "fixed_controller_settings",
    "flat_items",
    "merge_overlays",
    "outside_space",
    "preset_toml",
]

# Hard limits of the simulator for each kind of gain: (lo, hi, lo_inclusive, hi_inclusive).
_OPEN_POS = (0.0, math.inf, False, False)
_NONNEG = (0.0, math.inf, True, False)
_ALPHA = (1.0, 2.0, False, False)
_UNIT = (0.0, 1.0, False, False)


class SpaceError(InputError):
    """A search-space definition is invalid (one line, naming the parameter)."""


@dataclass(frozen=True)
class Param:
    """One tuned number.

    ``keys`` are the dotted scenario keys it writes (``controller.asmc.r[0]`` indexes a
    vector); ``low``/``high`` the range, ``log`` whether it is sampled on a log scale;
    ``fixed`` a value that is written but not tuned; ``allowed`` the simulator's range
    for the keys (checked against the bounds); ``why`` the physics behind the range.
    """

    name: str
    keys: tuple[str, ...]
    low: float
    high: float
    log: bool = True
    fixed: float | None = None
    allowed: tuple[float, float, bool, bool] = _OPEN_POS
    why: str = ""

    @property
    def centre(self) -> float:
        """The middle of the range in the parameter's own scale (where CMA-ES starts)."""
        if self.fixed is not None:
            return self.fixed
        if self.log:
            return math.sqrt(self.low * self.high)
        return 0.5 * (self.low + self.high)

    def check(self) -> None:
        """Raise SpaceError unless the bounds are usable and inside the simulator's range."""
        lo, hi, lo_in, hi_in = self.allowed

        def inside(v: float) -> bool:
            return math.isfinite(v) and (v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)

        rng = f"{'[' if lo_in else '('}{lo:g}, {'inf' if math.isinf(hi) else format(hi, 'g')}{']' if hi_in else ')'}"
        if self.fixed is not None:
            if not inside(self.fixed):
                raise SpaceError(f"{self.name}: fixed = {self.fixed:g} is outside the allowed range {rng}")
            return
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise SpaceError(f"{self.name}: bounds [{self.low:g}, {self.high:g}] must be finite")
        if not self.low < self.high:
            raise SpaceError(f"{self.name}: low = {self.low:g} must be below high = {self.high:g}")
        if self.log and self.low <= 0:
            raise SpaceError(f"{self.name}: low = {self.low:g} must be > 0 on a log scale")
        for what, v in (("low", self.low), ("high", self.high)):
            if not inside(v):
                raise SpaceError(f"{self.name}: {what} = {v:g} is outside the allowed range {rng}")


def _axis_params(prefix: str, axes: tuple[str, ...], guess: Mapping[str, float], label: str) -> list[Param]:
    def keys(g: str) -> tuple[str, ...]:
        return tuple(f"controller.arsmc.{a}.{g}" for a in axes)

    # (gain, low, high, log, allowed, why); ranges centred on the guess
    spec: list[tuple[str, float, float, bool, tuple[float, float, bool, bool], str]] = []

    def around(g: str, factor: float, allowed: tuple[float, float, bool, bool], why: str) -> None:
        c = guess[g]
        spec.append((g, c / factor, c * factor, True, allowed, why))

    around("lam", 10.0, _OPEN_POS, "NTSM (9) weight of sig^alpha(e_dot); small = e follows eps fast")
    spec.append(("alpha", 1.02, 1.5, False, _ALPHA,
                 "NTSM exponent; near 1 the law is nearly linear (no discrete-time limit cycle)"))
    spec.append(("beta", 0.5, 0.98, False, _UNIT, "(12) exponent; small = sign-like (chatters), eq. (16) t_eps"))
    around("omega", 20.0, _OPEN_POS, "(11): sliding-phase rate, eq. (16) t_eps = |eps0|^(1-beta)/(omega(1-beta))")
    around("k1", 50.0, _OPEN_POS, "(19) linear reaching gain, scaled by J/(lam alpha) |e_dot|^(1-alpha)")
    around("k2", 50.0, _OPEN_POS, "(19) power reaching gain")
    spec.append(("nu", 0.5, 0.98, False, _UNIT, "(19) reaching exponent; near 1 = smooth"))
    around("eta0", 100.0, _NONNEG, "(20) adaptation rate of b0_hat (Lemma 1 needs b_hat >= |Delta|)")
    around("eta1", 100.0, _NONNEG, "(20) adaptation rate of b1_hat")
    around("eta2", 100.0, _NONNEG, "(20) adaptation rate of b2_hat")
    return [Param(f"{prefix}.{g}", keys(g), lo, hi, log, None, allowed, f"{label}: {why}")
            for g, lo, hi, log, allowed, why in spec]


def _default_space() -> tuple[Param, ...]:
    asmc = [
        Param("asmc.c1", ("controller.asmc.c1",), 2.0, 50.0, True, None, _OPEN_POS,
              "reaching gain c1: damping of the adaptation loop m s'' + m c1 s' + beta_z2 g^2 s = 0; "
              "U1(0) ~ m0 (g + (c1 + r_z) |e_z'(0)|) <= 2 m0 g caps c1 + r_z near g / 0.4 = 24 in case 1"),
        Param("asmc.r_xy", ("controller.asmc.r[0]", "controller.asmc.r[1]"), 0.2, 20.0, True, None, _OPEN_POS,
              "x/y surface gain: time constant 1/r (Table 2's 0.005 is 200 s)"),
        Param("asmc.r_z", ("controller.asmc.r[2]",), 0.3, 30.0, True, None, _OPEN_POS,
              "z surface gain: z floor |m'| / (beta_z2 g r_z) of a mass ramp"),
        Param("asmc.beta1_xy", ("controller.asmc.beta1[0]", "controller.asmc.beta1[1]"), 0.02, 200.0, True, None,
              _NONNEG, "x/y disturbance adaptation (integral action)"),
        Param("asmc.beta1_z", ("controller.asmc.beta1[2]",), 0.01, 100.0, True, None, _NONNEG,
              "z disturbance adaptation; with beta_z2 g^2 it splits the thrust estimate between Delta_hat_z and "
              "m_hat (not separately identifiable)"),
        Param("asmc.beta2_z", ("controller.asmc.beta2[0]", "controller.asmc.beta2[1]", "controller.asmc.beta2[2]"),
              0.1, 40.0, True, None, _NONNEG,
              "mass adaptation: a drop of dm needs int s_z dt = dm / (beta_z2 g); only beta_z2 acts"),
        Param("td.eps", ("controller.td.eps",), 0.005, 0.08, True, None, _OPEN_POS,
              "tracking-differentiator time scale: lag of the commanded angles"),
        Param("arsmc.e_dot_floor", ("controller.arsmc.e_dot_floor",), 1e-5, 1e-1, True, None, _OPEN_POS,
              "floor delta of |e_dot|^(1-alpha): caps the near-zero gain of (18), (19)"),
    ]
    rp_guess = {"lam": 0.1, "omega": 5.0, "k1": 20.0, "k2": 20.0, "eta0": 1.0, "eta1": 1.0, "eta2": 1.0}
    yaw_guess = {"lam": 0.1, "omega": 6.0, "k1": 20.0, "k2": 20.0, "eta0": 0.1, "eta1": 0.1, "eta2": 0.1}
    return (tuple(asmc) + tuple(_axis_params("arsmc.rp", ("phi", "theta"), rp_guess, "roll/pitch"))
            + tuple(_axis_params("arsmc.yaw", ("psi",), yaw_guess, "yaw")))


#: The default search space (28 parameters).
DEFAULT_SPACE: tuple[Param, ...] = _default_space()


def space_names(space: Sequence[Param] = DEFAULT_SPACE) -> list[str]:
    """The names of the parameters of ``space``, in order."""
    return [p.name for p in space]


def _by_name(space: Sequence[Param]) -> dict[str, Param]:
    return {p.name: p for p in space}


def _unknown(name: str, space: Sequence[Param]) -> SpaceError:
    return SpaceError(f"unknown parameter {name!r}; the parameters are: " + ", ".join(space_names(space)))


def _float(text: Any, what: str) -> float:
    if isinstance(text, bool):
        raise SpaceError(f"{what} = {text!r} is not a number")
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise SpaceError(f"{what} = {text!r} is not a number") from None
    return v


def _replace(space: Sequence[Param], name: str, **changes: Any) -> tuple[Param, ...]:
    by = _by_name(space)
    if name not in by:
        raise _unknown(name, space)
    new = dataclasses.replace(by[name], **changes)
    new.check()
    return tuple(new if p.name == name else p for p in space)


def load_space(path: str | Path | None, base: Sequence[Param] = DEFAULT_SPACE) -> tuple[Param, ...]:
    """The base space with a space file's changes; ``None`` returns the base (checked)."""
    space = tuple(base)
    if path is not None:
        p = Path(path)
        try:
            data = read_toml(p, "space")
        except TomlFileError as exc:
            raise SpaceError(str(exc)) from None
        for name, spec in _flatten_space(data):
            if not isinstance(spec, dict):
                raise SpaceError(f"{p}: [{name}] must be a table with low/high/log or fixed")
            bad = [k for k in spec if k not in ("low", "high", "log", "fixed")]
            if bad:
                raise SpaceError(f"{p}: unknown key {bad[0]!r} in [{name}]; allowed keys: low, high, log, fixed")
            ch: dict[str, Any] = {}
            for k in ("low", "high", "fixed"):
                if k in spec:
                    ch[k] = _float(spec[k], f"{name}.{k}")
            if "log" in spec:
                if not isinstance(spec["log"], bool):
                    raise SpaceError(f"{p}: {name}.log = {spec['log']!r} must be true or false")
                ch["log"] = spec["log"]
            try:
                space = _replace(space, name, **ch)
            except SpaceError as exc:
                raise SpaceError(f"{p}: {exc}") from None
    for prm in space:
        prm.check()
    return space


def _flatten_space(data: Mapping[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    """Tables whose keys are low/high/log/fixed are parameters; others nest (asmc.c1 = [asmc.c1] or [asmc] c1)."""
    for k, v in data.items():
        name = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and v and not any(kk in ("low", "high", "log", "fixed") for kk in v):
            yield from _flatten_space(v, name)
        else:
            yield name, v


_BOUND_RE = re.compile(r"^\s*(?P<name>[\w.]+)\s*=\s*(?P<lo>[^:]+):(?P<hi>[^:]+)\s*$")
_FIX_RE = re.compile(r"^\s*(?P<name>[\w.]+)\s*=\s*(?P<v>[^:=]+)\s*$")


def apply_bound_args(space: Sequence[Param], args: Sequence[str]) -> tuple[Param, ...]:
    """``NAME=LOW:HIGH`` strings (``--bound``) applied to the space."""
    out = tuple(space)
    for a in args:
        m = _BOUND_RE.match(a)
        if not m:
            raise SpaceError(f"--bound {a!r} must look like NAME=LOW:HIGH, e.g. asmc.c1=2:30")
        lo = _float(m.group("lo").strip(), f"--bound {m.group('name')} low")
        hi = _float(m.group("hi").strip(), f"--bound {m.group('name')} high")
        out = _replace(out, m.group("name"), low=lo, high=hi, fixed=None)
    return out


def apply_fix_args(space: Sequence[Param], args: Sequence[str]) -> tuple[Param, ...]:
    """``NAME=VALUE`` strings (``--fix``) applied to the space."""
    out = tuple(space)
    for a in args:
        m = _FIX_RE.match(a)
        if not m:
            raise SpaceError(f"--fix {a!r} must look like NAME=VALUE, e.g. arsmc.yaw.nu=0.8")
        out = _replace(out, m.group("name"), fixed=_float(m.group("v").strip(), f"--fix {m.group('name')}"))
    return out


# --------------------------------------------------------------------------------------
# Values <-> partial scenarios
# --------------------------------------------------------------------------------------

_KEY_RE = re.compile(r"^(?P<path>[\w.]+?)(?:\[(?P<idx>\d)\])?$")


def _split(key: str) -> tuple[list[str], int | None]:
    m = _KEY_RE.match(key)
    assert m, key
    return m.group("path").split("."), (int(m.group("idx")) if m.group("idx") is not None else None)


def _get(sc: Scenario, parts: Sequence[str]) -> Any:
    obj: Any = sc
    for p in parts:
        obj = getattr(obj, p)
    return obj


def overlay_from_values(values: Mapping[str, float], space: Sequence[Param], base: Scenario) -> dict[str, Any]:
    """The partial scenario (nested dict) that writes ``values`` (and the fixed parameters).

    Vector keys (``r[0]``) are completed from ``base`` so that the other elements keep
    their values.
    """
    out: dict[str, Any] = {}
    for prm in space:
        v = prm.fixed if prm.fixed is not None else values.get(prm.name)
        if v is None:
            continue
        for key in prm.keys:
            parts, idx = _split(key)
            node = out
            for p in parts[:-1]:
                node = node.setdefault(p, {})
            leaf = parts[-1]
            if idx is None:
                node[leaf] = float(v)
            else:
                vec = node.get(leaf)
                if vec is None:
                    vec = [float(x) for x in _get(base, parts)]
                vec[idx] = float(v)
                node[leaf] = vec
    return out


def flat_items(node: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested dict as {dotted key: value} (tables flattened)."""
    out: dict[str, Any] = {}
    for k, v in node.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, Mapping):
            out.update(flat_items(v, key))
        else:
            out[key] = v
    return out


def fixed_controller_settings(scenarios: Sequence[Scenario]) -> tuple[dict[str, Any], list[str]]:
    """The [controller] keys every tuning scenario sets alike, away from the schema's default.

    A study searches only its space; the rest of the controller it flew came from the
    scenario files (e.g. ``asmc.scale_rates_by_mass = true``, the actuator limits), and the
    tuned gains are only valid with them. Returns (those keys as a nested ``{"controller":
    ...}`` overlay, the dotted keys the scenarios set differently: not written, since no one
    value is the one the gains were tuned with).
    """
    default = flat_items(scenario_to_dict(Scenario())["controller"])
    each = [flat_items(scenario_to_dict(sc)["controller"]) for sc in scenarios]
    keys = sorted({k for f in each for k, v in f.items() if v != default.get(k)})
    fixed: dict[str, Any] = {}
    differing: list[str] = []
    for k in keys:
        vals = [f.get(k) for f in each]
        if any(v != vals[0] for v in vals[1:]):
            differing.append(f"controller.{k}")
        elif vals[0] is not None:
            node = fixed
            parts = k.split(".")
            for p in parts[:-1]:
                node = node.setdefault(p, {})
            node[parts[-1]] = vals[0]
    return ({"controller": fixed} if fixed else {}), differing


def merge_overlays(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``top``'s keys put over it, table by table (``top`` wins)."""
    out: dict[str, Any] = {k: (merge_overlays(v, {}) if isinstance(v, Mapping) else v) for k, v in base.items()}
    for k, v in top.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge_overlays(out[k], v)
        else:
            out[k] = merge_overlays(v, {}) if isinstance(v, Mapping) else v
    return out


def outside_space(overlay: Mapping[str, Any], space: Sequence[Param]) -> dict[str, Any]:
    """The keys of a preset (nested dict) that no parameter of ``space`` writes: its fixed
    settings (``controller.asmc.scale_rates_by_mass``, ``[controller.actuator]``, ...).

    ``tune --start PRESET`` flies every trial with them, so the start trial flies the preset
    as ``tune --evaluate PRESET`` does. A vector key (``r``) is dropped whole when a parameter
    writes one of its elements (``r[0]``).
    """
    written = {".".join(_split(key)[0]) for prm in space for key in prm.keys}
    out: dict[str, Any] = {}
    for key, v in flat_items(overlay).items():
        if key in written:
            continue
        node = out
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = v
    return out


def values_from_scenario(sc: Scenario, space: Sequence[Param] = DEFAULT_SPACE) -> dict[str, float]:
    """Each parameter's value in ``sc`` (its first key; e.g. the paper's Table 2 in the case files)."""
    out: dict[str, float] = {}
    for prm in space:
        parts, idx = _split(prm.keys[0])
        v = _get(sc, parts)
        out[prm.name] = float(v[idx] if idx is not None else v)
    return out


def preset_toml(overlay: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """A preset file (partial scenario) for the nested dict ``overlay``, with ``# header`` lines;
    floats are written so that they read back exactly (a preset flies exactly the trial's gains)."""
    return dumps_toml(overlay, header)
