"""``quav-harness robustness``: a seeded Monte Carlo study of the controllers under faults.

    quav-harness robustness [--out DIR] [--samples N] [--jobs J] [--seed S] [--duration S]
                            [--controllers LIST] [--preset FILE] [--scheduler ADDRESS] [--chunk K]
                            [--no-figures] [--quiet]

Each *sample* is one draw of the flight conditions; every controller
(``asmc-arsmc``, ``asmc-smc``, ``asmc-bsmc``, and the PX4-style PID baseline ``pid``, beyond
the paper, with the same limits and mixer) flies the same sample (a paired
design: the controllers see identical conditions, noise included). Sample ``k``
of seed ``S`` depends only on ``(S, k)`` (``numpy.random.default_rng([S, k])``),
so a bigger study extends a smaller one. What a sample draws
(:func:`~quav_harness.studies.robustness.draws.draw_sample`, ranges in :data:`~quav_harness.studies.robustness.draws.RANGES`):

- the reference: the trajectory, vehicle and gains of one of the shipped
  scenario files ``case1.toml``, ``case2.toml``, ``case3.toml`` (uniform), with
  ``--preset`` overlaid (e.g. ``paper-vehicle-tuned``: the tuned gains judged here too);
- the disturbance: the ``sines`` preset (docs/scenarios.md) with every term's
  phase redrawn uniform in [0, 2 pi) and a scale uniform in [0, 3];
- the true mass profile (the controller assumes m_hat0 = the vehicle's mass, 2 kg): initial
  mass uniform in [1.7, 2.3] kg, then one of ``constant``, ``ramp`` (linear
  change of dm over 3-10 s from t1 in [1, 6] s), ``drop`` (a step of dm at t1 in
  [2, 10] s) or ``two-drops`` (dm/2 at t1 in [2, 6] s and t1 + [2, 6] s), with dm
  uniform in [-0.4, 1.0] kg (negative: a payload is picked up); with ``--vehicle`` the
  masses are relative to the vehicle's: these ranges times m / 2 kg (0.85-1.15 m, dm -0.2..0.5 m);
- with ``--sensor-offset-max R``, the sensor point: a direction uniform on the sphere and a
  distance uniform in [0, R] m from the CoM, from a stream of its own (the other draws stay
  those of the same seed); the controller is not told (``measurement.offset_correction`` 0),
  as an autopilot whose EKF2_IMU_POS_* is left at zero;
- the initial offset from rest at p_d(0): a level L uniform in [0, 1] times
  per-component uniform draws in +-(0.2 m position, 1 m/s velocity, 0.4 rad
  roll and pitch, 0.5 rad yaw, 2 rad/s body rates);
- the measurement noise (white, per controller step): a level N uniform in
  [0, 1] times the standard deviations (0.05 m, 0.1 m/s, 0.01 rad, 0.1 rad/s) of
  position, velocity, attitude and body rate, with a drawn noise seed;
- the measurement delay: an integer uniform in [0, 50] periods of 0.4 ms
  (:data:`~quav_harness.studies.robustness.settings.DRAW_PERIOD_S`; 0-20 ms), flown at the controller rate as the whole number of
  its periods nearest to that time (``--rate``: 2.5 kHz by default, where they are the same).

The vehicle is a realistic 2 kg quadrotor (the shipped preset ``realistic-vehicle.toml``,
:data:`~quav_harness.studies.robustness.settings.VEHICLE_PRESET`): X motor mixer with 0.4-9.8 N per motor (thrust to
weight 2 at 2 kg), collective thrust U1 in [1.6, 39.2] N, |U2|, |U3| <= 1 N m,
|U4| <= 0.3 N m, commanded tilt <= 0.6 rad (34 deg). ``--vehicle FILE`` flies another
vehicle (a vehicle file, docs/vehicles.md) in every case, with those limits scaled to it
(:func:`quav_harness.scenario.vehicle.scale_limits`: forces by the weight ratio, roll and pitch
torques also by the arm ratio). Plant RK4 step 2e-4 s,
controller every 2 steps (0.4 ms, 2.5 kHz), 15 s flights recorded every 10 ms.

Outcome of one flight (:func:`~quav_harness.studies.robustness.outcome.classify_summary`, on the batch
simulator's summary), exactly one of

- ``diverges``: the simulator stopped the run (``SimResult.diverged``: a
  non-finite state, a position error above 10 m on an axis, |phi| or |theta|
  above 1.5 rad, or a body rate above 100 rad/s), or a recorded U1..U4 is not
  finite;
- ``flies``: not diverged, and max over t >= 5 s of the position error norm
  ||p - p_d|| (on the 10 ms grid) is at most :data:`~quav_harness.studies.robustness.settings.FLY_THRESHOLD_M` = 0.5 m;
- ``degraded``: neither (bounded, but off the reference by more than 0.5 m);

and independently ``saturates``: ``SimResult.flags_seen`` (the OR of every
controller step's flags, not only the recorded rows) contains any of
``SAT_U1..SAT_U4``, ``TILT_LIMIT`` or ``MOTOR_SAT``.

Outputs in ``DIR/robustness/``: ``flights.csv`` (one row per flight: the draw,
the outcome, the metrics), ``summary.csv`` and ``summary.md`` (per controller:
rates with Wilson 95 % intervals), ``study.json`` (settings, ranges, summary,
wall time), ``robustness.png`` and ``scenarios/sample-NNNN.toml``: every sample as a
scenario file (:func:`~quav_harness.studies.robustness.scenarios.sample_scenario`) that ``quav-harness run`` flies again, bit for bit,
with the study's controllers (a row of ``flights.csv`` names its sample). Flights run in chunks of ``--chunk`` on the batch
simulator (``quavctl.simulate_batch`` with summaries: no recording is kept), on
``--jobs`` local threads or, with ``--scheduler``, on a Dask cluster
(:mod:`quav_harness.common.cluster`, docs/scale.md), with a progress bar
(:mod:`quav_harness.common.progress`: tqdm on stderr on a terminal) or a progress line
every 10 % of the flights on the client. The records do not depend on where they were
flown: the same seed gives the same tables. Ctrl-C writes the flights finished by then
(marked as interrupted) and exits with status 130.

The package, one job a module, each importing only the ones before it:
:mod:`~quav_harness.studies.robustness.settings` (:class:`~quav_harness.studies.robustness.settings.StudySettings`, the outcome thresholds),
:mod:`~quav_harness.studies.robustness.draws` (:data:`~quav_harness.studies.robustness.draws.RANGES`, :class:`~quav_harness.studies.robustness.draws.Sample`, the seeded draws),
:mod:`~quav_harness.studies.robustness.scenarios` (a sample as a scenario and a ``quavctl.SimConfig``),
:mod:`~quav_harness.studies.robustness.outcome` (a flight's outcome from its recording or summary),
:mod:`~quav_harness.studies.robustness.flights` (the chunks on the batch simulator, local or on Dask),
:mod:`~quav_harness.studies.robustness.summary` (the rates, intervals and breakdown; summary.md),
:mod:`~quav_harness.studies.robustness.figure` (robustness.png),
:mod:`~quav_harness.studies.robustness.outputs` (the files) and
:mod:`~quav_harness.studies.robustness.command` (the command line). The names below are the
study's public functions, importable from the package as before.
"""

from __future__ import annotations

# CONTROLLERS: the controllers compared, the harness's one list (the paper's controllers 1-3,
# then the PX4-style PID baseline, beyond the paper; docs/controllers.md)
from quav_harness.scenario.schema import CONTROLLERS
from quav_harness.studies.robustness.draws import RANGES, Sample, draw_sample, draw_samples, settings_samples
from quav_harness.studies.robustness.figure import plot_study
from quav_harness.studies.robustness.flights import chunks_of, fly_chunk, fly_draws, run_study
from quav_harness.studies.robustness.outcome import FlightRecord, classify, classify_summary, sat_flags
from quav_harness.studies.robustness.outputs import write_outputs, write_sample_scenarios
from quav_harness.studies.robustness.scenarios import delay_periods, draw_scenario, sample_config, sample_scenario
from quav_harness.studies.robustness.settings import (
    DRAW_PERIOD_S,
    FLY_THRESHOLD_M,
    SETTLE_S,
    VEHICLE_PRESET,
    StudySettings,
)
from quav_harness.studies.robustness.summary import paired, summarize, wilson

__all__ = [
    "CONTROLLERS",
    "DRAW_PERIOD_S",
    "FLY_THRESHOLD_M",
    "SETTLE_S",
    "RANGES",
    "sat_flags",
    "StudySettings",
    "Sample",
    "FlightRecord",
    "draw_sample",
    "draw_samples",
    "settings_samples",
    "VEHICLE_PRESET",
    "sample_scenario",
    "sample_config",
    "delay_periods",
    "draw_scenario",
    "classify",
    "classify_summary",
    "fly_chunk",
    "fly_draws",
    "chunks_of",
    "run_study",
    "wilson",
    "summarize",
    "paired",
    "write_outputs",
    "write_sample_scenarios",
    "plot_study",
]
