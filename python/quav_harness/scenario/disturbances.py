"""Disturbance presets and the seeded band-limited random disturbance.

Channels are, in order, x, y, z (m/s^2) and phi, theta, psi (rad/s^2): the
Delta_j of eq. (4). Every channel is a sum of sines
``f(t) = offset + rate t + sum amp sin(omega t + phase)`` (``quavctl.SineSeries``).

Presets (the paper's Fig. 3 is not available; these are the project's choices,
identical to ``quavctl.Disturbance.sines()`` / ``bias_sines()`` / ``none()``):

- ``sines``: two sines per channel (see :data:`SINES`);
- ``bias_sines``: ``sines`` at half amplitude plus constant biases (:data:`BIASES`);
- ``none``: zero;
- ``random``: :func:`random_channels` -- ``n_sines`` sines per channel with
  frequencies uniform in ``band`` (rad/s), uniform random phases, and amplitudes
  normalised so that each channel's RMS equals ``rms[j]``.

Each is multiplied by ``scale``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "CHANNELS",
    "SINES",
    "BIASES",
    "ChannelSpec",
    "preset_channels",
    "random_channels",
    "evaluate",
    "rms_of",
    "make",
    "to_quavctl",
]

CHANNELS: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")

_HALF_PI = math.pi / 2

#: The ``sines`` preset: per channel, (amp, omega [rad/s], phase [rad]) terms.
SINES: tuple[tuple[tuple[float, float, float], ...], ...] = (
    ((0.2, 0.5, 0.0), (0.1, 2.1, 0.3)),  # x [m/s^2]
    ((0.2, 0.7, _HALF_PI), (0.1, 1.9, 1.1)),  # y
    ((0.3, 0.9, 0.0), (0.1, 3.1, 0.7)),  # z
    ((0.5, 1.3, 0.0), (0.2, 4.7, 0.2)),  # phi [rad/s^2]
    ((0.5, 1.1, _HALF_PI), (0.2, 5.3, 0.4)),  # theta
    ((0.3, 0.9, 0.0), (0.1, 3.7, 0.9)),  # psi
)

#: Constant biases of ``bias_sines`` (x, y, z, phi, theta, psi).
BIASES: tuple[float, ...] = (0.1, -0.1, 0.2, 0.2, -0.2, 0.1)


@dataclass(frozen=True)
class ChannelSpec:
    """One disturbance channel: offset + rate t + sum amp sin(omega t + phase)."""

    offset: float = 0.0
    rate: float = 0.0
    terms: tuple[tuple[float, float, float], ...] = ()

    def scaled(self, k: float) -> ChannelSpec:
        return ChannelSpec(self.offset * k, self.rate * k, tuple((a * k, w, p) for a, w, p in self.terms))


def preset_channels(kind: str) -> list[ChannelSpec]:
    """The six channels of a preset (unscaled): ``sines``, ``bias_sines`` or ``none``."""
    if kind == "sines":
        return [ChannelSpec(0.0, 0.0, terms) for terms in SINES]
    if kind == "bias_sines":
        return [ChannelSpec(b, 0.0, tuple((a / 2, w, p) for a, w, p in terms)) for b, terms in zip(BIASES, SINES)]
    if kind == "none":
        return [ChannelSpec() for _ in CHANNELS]
    raise ValueError(f"disturbance kind = {kind!r} is not a preset: choose 'sines', 'bias_sines' or 'none'")


def random_channels(
    seed: int,
    band: tuple[float, float] = (0.5, 5.0),
    rms: float | Sequence[float] = (0.1, 0.1, 0.1, 0.3, 0.3, 0.1),
    n_sines: int = 8,
) -> list[ChannelSpec]:
    """A seeded band-limited random disturbance, as six channels of ``n_sines`` sines.

    With ``rng = numpy.random.default_rng(seed)``, per channel in the order x, y,
    z, phi, theta, psi: frequencies ``rng.uniform(lo, hi, n_sines)`` [rad/s],
    phases ``rng.uniform(0, 2 pi, n_sines)``, raw amplitudes
    ``rng.uniform(0.5, 1.5, n_sines)`` scaled so that the channel's RMS
    ``sqrt(sum amp_k^2 / 2)`` equals ``rms[j]``. (That is the long-time RMS of a
    sum of sines of distinct frequencies; the draw makes equal frequencies
    happen with probability zero.) The same seed gives the same signals.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is outside the allowed range: an integer >= 0")
    lo, hi = float(band[0]), float(band[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"band = [{lo:g}, {hi:g}] is outside the allowed range 0 < lo < hi < inf")
    if isinstance(n_sines, bool) or not isinstance(n_sines, (int, np.integer)) or not 1 <= n_sines <= 8:
        raise ValueError(f"n_sines = {n_sines!r} is outside the allowed range [1, 8]")
    rms_arr = np.broadcast_to(np.asarray(rms, dtype=float), (len(CHANNELS),)) if np.ndim(rms) == 0 else np.asarray(
        rms, dtype=float)
    if rms_arr.shape != (len(CHANNELS),):
        raise ValueError(f"rms has {rms_arr.size} values: expected one or 6 (x, y, z, phi, theta, psi)")
    if not np.all(np.isfinite(rms_arr) & (rms_arr >= 0)):
        raise ValueError(f"rms = {rms_arr.tolist()} is outside the allowed range [0, inf)")
    rng = np.random.default_rng(int(seed))
    out: list[ChannelSpec] = []
    for j in range(len(CHANNELS)):
        omega = rng.uniform(lo, hi, n_sines)
        phase = rng.uniform(0.0, 2.0 * math.pi, n_sines)
        raw = rng.uniform(0.5, 1.5, n_sines)
        amp = raw * (rms_arr[j] / math.sqrt(float(np.sum(raw**2)) / 2.0))
        out.append(ChannelSpec(0.0, 0.0, tuple((float(a), float(w), float(p)) for a, w, p in zip(amp, omega, phase))))
    return out


def evaluate(channels: Sequence[ChannelSpec], t: npt.ArrayLike, scale: float = 1.0) -> npt.NDArray[np.float64]:
    """Values of the channels on the times ``t``: an array of shape (len(t), n_channels)."""
    tt = np.asarray(t, dtype=float).reshape(-1)
    out = np.empty((tt.size, len(channels)))
    for j, c in enumerate(channels):
        f = c.offset + c.rate * tt
        for a, w, p in c.terms:
            f = f + a * np.sin(w * tt + p)
        out[:, j] = scale * f
    return out


def rms_of(channel: ChannelSpec) -> float:
    """Long-time RMS of a channel with a zero rate (sines of distinct frequencies)."""
    if channel.rate != 0.0:
        return math.inf
    return math.sqrt(channel.offset**2 + sum(a * a for a, _, _ in channel.terms) / 2.0)


def channels_for(
    kind: str,
    seed: int = 0,
    band: tuple[float, float] = (0.5, 5.0),
    rms: float | Sequence[float] = (0.1, 0.1, 0.1, 0.3, 0.3, 0.1),
    n_sines: int = 8,
) -> list[ChannelSpec]:
    """The six (unscaled) channels of ``kind``: a preset or ``random``."""
    if kind == "random":
        return random_channels(seed, band, rms, n_sines)
    return preset_channels(kind)


def to_quavctl(channels: Sequence[ChannelSpec], scale: float = 1.0) -> Any:
    """A ``quavctl.Disturbance`` with these channels and scale."""
    import quavctl

    if len(channels) != len(CHANNELS):
        raise ValueError(f"a disturbance has 6 channels (x, y, z, phi, theta, psi), got {len(channels)}")
    if not math.isfinite(scale) or scale < 0:
        raise ValueError(f"scale = {scale:g} is outside the allowed range [0, inf)")
    d = quavctl.Disturbance()
    d.channels = [quavctl.SineSeries(offset=c.offset, rate=c.rate, terms=list(c.terms)) for c in channels]
    d.scale = scale
    return d


def make(
    kind: str,
    scale: float = 1.0,
    seed: int = 0,
    band: tuple[float, float] = (0.5, 5.0),
    rms: float | Sequence[float] = (0.1, 0.1, 0.1, 0.3, 0.3, 0.1),
    n_sines: int = 8,
) -> Any:
    """A ``quavctl.Disturbance`` of ``kind`` (``sines``, ``bias_sines``, ``none``, ``random``)."""
    import quavctl

    if not math.isfinite(scale) or scale < 0:
        raise ValueError(f"scale = {scale:g} is outside the allowed range [0, inf)")
    if kind in ("sines", "bias_sines", "none"):
        d = getattr(quavctl.Disturbance, kind)()
        d.scale = scale
        return d
    if kind == "random":
        return to_quavctl(random_channels(seed, band, rms, n_sines), scale)
    raise ValueError(f"disturbance kind = {kind!r} is not allowed: choose 'sines', 'bias_sines', 'none' or 'random'")
