"""SIANA Motion from Python: gait metrics from one foot-mounted IMU.

One 6-DoF IMU (accelerometer + gyroscope) on the instep of the right shoe
gives, per stride, the 14 metrics of the SIANA Motion thesis (2022): step,
stride, stance and swing time, stride length, vertical oscillation, speed,
forces, energy and power, plus totals. The computation is the Rust library
behind the ``siana`` command; results are the same numbers, with the same
keys, as ``siana analyze FILE --json`` (docs/output.md).

Example::

    import siana
    result = siana.analyze("examples/pyshoe-jog.csv", preset="pyshoe")
    result["summary"]["stride_count"]          # 14. number of strides
    siana.strides_frame(result)                # pandas, one row per stride

Functions:

- :func:`analyze` — a recording (numpy array, pandas DataFrame, CSV or .npy path)
  to a dict: ``summary``, ``strides``, ``events``, ``calibration``, ``input``.
- :func:`calibrate` — Phase I alone from a standing rest, to reuse with
  ``analyze(..., calibration=)``.
- :func:`evaluate` — an analysis against a reference (simulator truth,
  PyShoe VICON or gaitmap mocap): RMSE, bias, ICC, Bland–Altman, detection.
- :func:`strides_frame`, :func:`events_frame`, :func:`summary_frame` —
  those results as pandas DataFrames (pandas is needed only for these).
- :func:`simulate` — a synthetic recording with exact truth (for tests,
  demos and examples/dask_cluster.py).

Errors in the input or the arguments raise ``ValueError`` with the CLI's
message (naming the file, line and column, or the parameter).
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__all__ = [
    "COLUMNS",
    "PRESETS",
    "METHODS",
    "SianaWarning",
    "analyze",
    "calibrate",
    "evaluate",
    "simulate",
    "trajectory",
    "strides_frame",
    "events_frame",
    "summary_frame",
    "__version__",
]

__version__: str = _native.VERSION


class SianaWarning(UserWarning):
    """A warning about the input that the CLI prints on stderr: saturated
    samples, gaps in ``time_s`` (the recording is analysed around them), no
    strides found. Silence it with ``warnings.simplefilter("ignore", siana.SianaWarning)``."""

#: The six input columns, in the order an (n, 6) array holds them.
COLUMNS: Tuple[str, ...] = ("acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z")

#: Input conventions (units, axes, rate) of known sources; see ``analyze``.
PRESETS: Tuple[str, ...] = ("siana", "pyshoe", "gaitmap")

#: Algorithm variants; ``gyro-zupt`` is the default and the most accurate.
METHODS: Tuple[str, ...] = ("gyro-zupt", "seed", "zupt", "kalman")

Recording = Union[np.ndarray, "os.PathLike[str]", str, Any]


def _rows(data: Any, given: Optional[str] = None) -> Tuple[np.ndarray, Optional[np.ndarray], str]:
    """(n, 6) float64 rows, optional time_s and a default name from an array
    or DataFrame (its columns named as ``columns=`` says, ``given``)."""
    columns = getattr(data, "columns", None)
    if columns is not None:  # a pandas (or pandas-like) DataFrame
        by_name = {str(c).lower(): c for c in columns}
        for part in (given or "").split(","):
            if "=" in part:
                role, name = (p.strip() for p in part.split("=", 1))
                role = "time_s" if role.lower() == "time" else role.lower()
                match = [c for c in columns if str(c).strip().lower() == name.lower()]
                if not match:
                    raise ValueError(f"<DataFrame>: columns names '{name}' for {role}, but it has {list(columns)}")
                by_name[role] = match[0]
        missing = [c for c in COLUMNS if c not in by_name]
        if missing:
            raise ValueError(
                f"<DataFrame>: no column '{missing[0]}' (it needs acc_x, acc_y, acc_z, "
                f"gyr_x, gyr_y, gyr_z; time_s is optional); it has {list(columns)}"
            )
        try:
            rows = np.asarray(data[[by_name[c] for c in COLUMNS]].to_numpy(), dtype=np.float64)
            time_s = (
                np.asarray(data[by_name["time_s"]].to_numpy(), dtype=np.float64)
                if "time_s" in by_name
                else None
            )
        except (TypeError, ValueError) as e:
            raise ValueError(f"<DataFrame>: the columns must be numbers: {e}") from None
        return rows, time_s, "<DataFrame>"
    try:
        rows = np.asarray(data, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"<array>: the samples must be numbers: {e}") from None
    if rows.ndim != 2 or rows.shape[1] != 6:
        raise ValueError(
            f"<array>: expected shape (n, 6) with columns acc_x, acc_y, acc_z, gyr_x, "
            f"gyr_y, gyr_z; got {rows.shape}"
        )
    return rows, None, "<array>"


def _rest(rest_s: Any) -> Optional[Tuple[float, float]]:
    if rest_s is None:
        return None
    if isinstance(rest_s, str):
        parts = rest_s.split(":")
    else:
        parts = list(rest_s)
    try:
        start, end = (float(p) for p in parts)
    except (TypeError, ValueError):
        raise ValueError(
            f"invalid value {rest_s!r} for rest_s: expected (start_s, end_s) or 'START_S:END_S', e.g. (0, 8.5)"
        ) from None
    return start, end


def _columns(columns: Any) -> Optional[str]:
    """``columns`` as the native layer reads it: ``"ROLE=NAME,..."``."""
    if columns is None or isinstance(columns, str):
        return columns
    if isinstance(columns, Mapping):
        return ",".join(f"{role}={name}" for role, name in columns.items())
    raise ValueError(f"invalid value {columns!r} for columns: expected a dict {{role: name}} or 'ROLE=NAME,...'")


def _options(
    preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed, foot="right", columns=None
) -> Dict[str, Any]:
    """The native options dict: the input conventions and Phase I's
    arguments, with the analysis-only keys at their defaults."""
    return {
        "foot": foot,
        "columns": _columns(columns),
        "preset": preset,
        "rate_hz": None if rate_hz is None else float(rate_hz),
        "acc_unit": acc_unit,
        "gyro_unit": gyro_unit,
        "axes": axes,
        "left_handed": bool(left_handed),
        "rest_s": _rest(rest_s),
        "acc_solver": acc_solver,
        "seed": int(seed),
        "method": "gyro-zupt",
        "mass_kg": None,
        "energy_constant": 1.0,
        "leg_length_m": None,
        "height_m": None,
        "beta": None,
        "stride_boundary": "initial-contact",
        "sensor_yaw": "auto",
        "calibration": None,
        "calibration_json": None,
        "poses": False,
    }


def _run(data: Any, name: Optional[str], options: Dict[str, Any], on_csv, on_samples) -> str:
    """Calls the native function for a CSV path or for rows, raises what the
    CLI prints on stderr (saturation, time gaps, no strides) as
    SianaWarning, and returns the JSON text."""
    if isinstance(data, (str, os.PathLike)):
        path = os.fspath(data)
        if name is not None:
            raise ValueError("name applies to arrays and DataFrames; a CSV is named by its path")
        text, notes = on_csv(path, options)
    else:
        rows, time_s, default = _rows(data, options.get("columns"))
        text, notes = on_samples(
            np.ascontiguousarray(rows).tobytes(),
            None if time_s is None else np.ascontiguousarray(time_s).tobytes(),
            default if name is None else str(name),
            options,
        )
    for note in notes:
        warnings.warn(note, SianaWarning, stacklevel=3)
    return text


def analyze(
    data: Recording,
    preset: Optional[str] = None,
    rate_hz: Optional[float] = None,
    mass_kg: Optional[float] = None,
    method: str = "gyro-zupt",
    *,
    acc_unit: Optional[str] = None,
    gyro_unit: Optional[str] = None,
    axes: Optional[str] = None,
    left_handed: bool = False,
    foot: str = "right",
    columns: Union[None, str, Mapping[str, str]] = None,
    rest_s: Union[None, str, Sequence[float]] = None,
    acc_solver: str = "closed-form",
    seed: int = 0,
    beta: Optional[float] = None,
    stride_boundary: str = "initial-contact",
    sensor_yaw: Union[str, float] = "auto",
    energy_constant: float = 1.0,
    name: Optional[str] = None,
    calibration: Union[None, str, "os.PathLike[str]", Mapping[str, Any]] = None,
    leg_length_m: Optional[float] = None,
    height_m: Optional[float] = None,
) -> Dict[str, Any]:
    """Compute gait events and the 14 metrics of one recording.

    The same computation, settings and output as ``siana analyze FILE --json``:
    for the same recording and options the returned dict equals the JSON the
    CLI writes (docs/output.md describes every key).

    Args:
        data: the recording, one of
            - a path (``str`` or ``os.PathLike``) to a CSV file with the columns
              ``acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z`` (``time_s``
              optional, other columns ignored), read exactly as the CLI reads it;
            - an ``(n, 6)`` array-like of numbers, columns in that order;
            - a pandas DataFrame with those columns (any order, any case;
              a ``time_s`` column is checked against the rate like the CLI
              checks it).
            Values are in the preset's units and axes (below). Start the
            recording with a few seconds standing still: the calibration
            uses that rest.
        preset: input conventions of a known source (default ``"siana"``;
            left out, the units a CSV header writes, e.g. ``acc_x [m/s^2]``,
            are used where ``acc_unit``/``gyro_unit`` are not given):
            ``"siana"`` the SIANA device: mG, mdeg/s, 400 Hz, left-handed frame;
            ``"pyshoe"`` PyShoe VICON: m/s², rad/s, 200 Hz, X fwd, Y right, Z down;
            ``"gaitmap"`` gaitmap foot frame: m/s², deg/s, 204.8 Hz, X toe, Y left, Z up.
        rate_hz: sample rate in Hz (default: the preset's).
        mass_kg: the runner's mass, kg; needed for the forces in newtons, the
            stiffnesses, ``running_power_w`` and the thesis's foot force,
            energy and power (else those are ``None`` and ``summary["notes"]`` says so).
        leg_length_m: the runner's leg length, m (great trochanter to the
            ground), for ``leg_stiffness_kn_m`` (as ``--leg-length``).
        height_m: the runner's standing height, m, when the leg length is not
            measured: the leg is taken as 0.53 × the height (as ``--height``).
        method: ``"gyro-zupt"`` (default, the most accurate: gait-cycle events
            from the sagittal angular rate, Kalman trajectory with stance velocity
            updates and RTS smoothing), ``"seed"`` (the 2022 thesis, faithfully),
            ``"zupt"`` or ``"kalman"`` (thesis events with those trajectories).
        acc_unit: override the preset's accelerometer unit: ``"mg"``, ``"g"``, ``"m/s2"``.
        gyro_unit: override the gyroscope unit: ``"mdps"``, ``"dps"``, ``"rad/s"``.
        axes: signed input columns giving the local X (right), Y (forward),
            Z (up) axes, e.g. ``"y,x,-z"``; a mirroring map needs ``left_handed=True``;
            ``"auto"`` finds them from the data (vertical from gravity, lateral
            from the swings, handedness from the swings ending at rest).
        left_handed: the input frame is left-handed.
        foot: ``"right"`` (default) or ``"left"``: the foot that carries the
            sensor, as ``--foot`` (a left foot is mirrored to a right foot for
            the analysis; its events fill the ``left_*`` keys, ``input.foot``
            says which); ``"auto"``: a best effort, the reading whose stances
            pronate more (as ``--foot auto``).
        columns: header names for the columns, as ``--columns``: a dict
            ``{"acc_x": "AccelX", ...}`` or ``"acc_x=AccelX,..."``, for CSV
            files and DataFrames (CSV headers such as ``AccX``, ``accel_x``,
            ``ax``, ``Gyr_X`` are also found without it; see docs/input.md).
        rest_s: the standing rest to calibrate from, ``(start_s, end_s)`` or
            ``"START_S:END_S"`` (default: detected within the first 10 s).
        acc_solver: ``"closed-form"`` (default, fast) or ``"qhadam"`` (the thesis's iterations).
        seed: seed of the gyroscope calibration's random windows (same seed, same result).
        beta: Madgwick gain of the ``"seed"`` method, rad/s (other methods refuse it).
        stride_boundary: ``"initial-contact"`` (default, as the thesis: each
            stride from a right landing to the next) or ``"mid-stance"``
            (between consecutive zero-velocity instants, like mocap references;
            the Kalman methods only, others fall back and say so in the notes).
        sensor_yaw: how the sensor sits on the foot about the vertical:
            ``"auto"`` (default; ``"gyro-zupt"``) finds the direction the foot
            travels in from its steps and, when it is 45° or more off the
            sensor's forward axis (a device turned in its mount), turns the
            axes by the nearest quarter turn (``result["mounting"]`` and the
            notes say so); or the angle in degrees from the sensor's forward
            axis to the foot's, counter-clockwise seen from above (180 for a
            sensor mounted backward, 0 to keep the axes as they are).
        energy_constant: the energy calibration constant K_E (SPEC eq. 49).
        name: what ``result["input"]["path"]`` and error messages call the
            recording (default: the path as given, ``"<array>"`` or ``"<DataFrame>"``).
        calibration: a calibration to use instead of calibrating from this
            recording's own rest (as ``siana analyze --calibration``): the
            dict :func:`calibrate` returned, or the path of a file saved by
            it or by ``siana calibrate REST.csv --out device.json``. The
            recording's rest still sets the initial tilt. ``acc_solver`` and
            ``seed`` do not apply; ``rest_s`` picks that rest with a
            multi-pose calibration (``calibrate(poses=True)``) and is refused
            with a rest's.

    Returns:
        A dict with the keys of docs/output.md: ``format``, ``method``,
        ``input``, ``calibration`` (K_A, gyro bias, K_omega, losses, rest),
        ``events`` (landing/toe-off times, s), ``strides`` (a list of dicts,
        one per stride) and ``summary`` (totals, means and ``notes``).
        Missing values are ``None``.

    Raises:
        ValueError: bad input or arguments, with the CLI's message (file,
            line and column — rows of an array count as CSV lines, row + 2 —
            or the parameter).

    Example:
        >>> import siana
        >>> rec = siana.simulate(speed_m_s=3.0, strides=10, seed=1)
        >>> r = siana.analyze(rec["data"], preset=rec["preset"], mass_kg=70)
        >>> r["summary"]["stride_count"]
        11
    """
    options = _analysis_options(
        preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed, calibration
    )
    options.update({"foot": foot, "columns": _columns(columns)})
    options.update(
        {
            "method": method,
            "mass_kg": None if mass_kg is None else float(mass_kg),
            "energy_constant": float(energy_constant),
            "leg_length_m": None if leg_length_m is None else float(leg_length_m),
            "height_m": None if height_m is None else float(height_m),
            "beta": None if beta is None else float(beta),
            "stride_boundary": stride_boundary,
            "sensor_yaw": _sensor_yaw(sensor_yaw),
        }
    )
    return json.loads(_run(data, name, options, _native.analyze_csv, _native.analyze_samples))


def _sensor_yaw(value) -> str:
    """``sensor_yaw`` as the native layer reads it: ``"auto"`` or degrees."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"invalid value {value!r} for sensor_yaw: expected \"auto\" or an angle in degrees")
    return repr(float(value))


def _analysis_options(
    preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed, calibration
) -> Dict[str, Any]:
    """The options of an analysis, with a saved calibration (a dict or a
    path) refused together with the flags it replaces, as the CLI does."""
    if seed < 0:
        raise ValueError(f"invalid value {seed} for seed: expected a whole number ≥ 0")
    if calibration is not None and (acc_solver != "closed-form" or seed != 0):
        # As the CLI's --calibration conflicts with --acc-solver and --seed;
        # rest_s is refused with a rest's calibration only (checked with the
        # file's kind, as the CLI's --rest).
        raise ValueError("calibration= reuses a saved calibration: acc_solver and seed do not apply")
    options = _options(preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed)
    if isinstance(calibration, Mapping):
        options["calibration_json"] = json.dumps(calibration)
    elif calibration is not None:
        options["calibration"] = os.fspath(calibration)
    return options


def trajectory(
    data: Recording,
    preset: Optional[str] = None,
    rate_hz: Optional[float] = None,
    *,
    method: str = "gyro-zupt",
    acc_unit: Optional[str] = None,
    gyro_unit: Optional[str] = None,
    axes: Optional[str] = None,
    left_handed: bool = False,
    foot: str = "right",
    columns: Union[None, str, Mapping[str, str]] = None,
    rest_s: Union[None, str, Sequence[float]] = None,
    acc_solver: str = "closed-form",
    seed: int = 0,
    sensor_yaw: Union[str, float] = "auto",
    name: Optional[str] = None,
    calibration: Union[None, str, "os.PathLike[str]", Mapping[str, Any]] = None,
):
    """The foot trajectory of one recording, one row per sample, as a pandas
    DataFrame: the table ``siana analyze FILE --trajectory OUT.csv`` writes
    (docs/output.md, "Trajectory CSV").

    Columns: ``time_s``; ``segment`` (1, 2, … between ``time_s`` gaps, each
    with its own origin); ``x_m, y_m, z_m`` the accelerometer's position
    (global frame: z up, x and y the sensor's right and forward axes at the
    standing rest, levelled by the shortest rotation, and turned as
    ``sensor_yaw`` turns the sensor); ``vx_m_s, vy_m_s, vz_m_s`` its velocity;
    ``qw, qx, qy, qz`` the attitude, sensor frame (so turned) to global (Hamilton); and
    ``zero_velocity`` (1 where the stance update applied).

    Args:
        data, preset, rate_hz, acc_unit, gyro_unit, axes, left_handed,
        foot, columns, rest_s, acc_solver, seed, sensor_yaw, name, calibration: as for :func:`analyze`.
        method: ``"gyro-zupt"`` (default), ``"kalman"`` or ``"zupt"``; the
            ``"seed"`` method integrates each stride apart and has no
            trajectory (refused).

    Raises:
        ValueError: as :func:`analyze`, or with ``method="seed"``.

    Example:
        >>> import siana
        >>> rec = siana.simulate(speed_m_s=3.0, strides=10, seed=1)
        >>> t = siana.trajectory(rec["data"], preset=rec["preset"])
        >>> len(t) == len(rec["data"]), list(t.columns[:5])
        (True, ['time_s', 'segment', 'x_m', 'y_m', 'z_m'])
    """
    import io

    pd = _pandas()
    options = _analysis_options(
        preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed, calibration
    )
    options.update({"foot": foot, "columns": _columns(columns)})
    options["method"] = method
    options["sensor_yaw"] = _sensor_yaw(sensor_yaw)
    text = _run(data, name, options, _native.trajectory_csv, _native.trajectory_samples)
    return pd.read_csv(io.StringIO(text))


def calibrate(
    data: Recording,
    preset: Optional[str] = None,
    rate_hz: Optional[float] = None,
    *,
    acc_unit: Optional[str] = None,
    gyro_unit: Optional[str] = None,
    axes: Optional[str] = None,
    left_handed: bool = False,
    foot: str = "right",
    columns: Union[None, str, Mapping[str, str]] = None,
    rest_s: Union[None, str, Sequence[float]] = None,
    acc_solver: str = "closed-form",
    seed: int = 0,
    name: Optional[str] = None,
    out: Union[None, str, "os.PathLike[str]"] = None,
    poses: bool = False,
) -> Dict[str, Any]:
    """Calibrate a sensor from a standing rest (Phase I alone), for reuse.

    The same computation and file as ``siana calibrate FILE --out OUT``:
    K_A, the gyroscope bias and K_omega from the recording's rest. A device
    is calibrated once and its calibration reused:
    ``siana.analyze(run, calibration=c)``.

    Args:
        data: the recording (a CSV path, an ``(n, 6)`` array or a DataFrame),
            as for :func:`analyze`; it must contain a standing rest.
        preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, foot,
            columns: the input conventions, as for :func:`analyze`.
        rest_s: the rest ``(start_s, end_s)`` or ``"START_S:END_S"``
            (default: detected within the first 10 s).
        acc_solver: ``"closed-form"`` (default) or ``"qhadam"``.
        seed: seed of the gyroscope calibration's random windows.
        name: the ``source`` recorded for an array or DataFrame.
        out: also write the calibration there (the file ``siana analyze
            --calibration`` reads).
        poses: the recording holds the shoe still in at least 9 distinct
            orientations (or the six axis-aligned poses), as ``siana
            calibrate --poses``: the accelerometer's offset, scale and
            misalignment and the gyro offset (``kind`` ``"poses"``,
            ``sensor_model`` and ``fit``); ``analyze(calibration=)`` then
            removes them before each recording's own rest levels it.

    Returns:
        The calibration file's content as a dict: ``format``
        (``"siana-calibration/2"``), ``kind`` (``"rest"``), ``source``, ``sample_rate_hz``,
        ``calibration`` (K_A, gyro bias, K_omega), ``report`` (losses and
        iterations), ``rest_s`` and ``rest_source``.

    Raises:
        ValueError: bad input or arguments, with the CLI's message.

    Example:
        >>> import siana
        >>> rec = siana.simulate(speed_m_s=3.0, strides=10, seed=1)
        >>> c = siana.calibrate(rec["data"], preset=rec["preset"])
        >>> c["format"], c["rest_source"]
        ('siana-calibration/2', 'detected')
        >>> r = siana.analyze(rec["data"], preset=rec["preset"], calibration=c)
    """
    if seed < 0:
        raise ValueError(f"invalid value {seed} for seed: expected a whole number ≥ 0")
    options = _options(preset, rate_hz, acc_unit, gyro_unit, axes, left_handed, rest_s, acc_solver, seed, foot, columns)
    options["poses"] = bool(poses)
    text = _run(data, name, options, _native.calibrate_csv, _native.calibrate_samples)
    if out is not None:
        _write_atomic(os.fspath(out), text.encode("utf-8"), data)
    return json.loads(text)


def _write_atomic(path: str, content: bytes, source: Any) -> None:
    """Writes `content` as the CLI writes an output: never over the input,
    through a temporary file in the same directory, renamed into place (the
    old file stays whole if anything fails)."""
    if isinstance(source, (str, os.PathLike)) and os.path.exists(path):
        if os.path.samefile(path, os.fspath(source)):
            raise ValueError(f"{path}: is the input recording; choose another output")
    folder = os.path.dirname(os.path.abspath(path))
    import tempfile

    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".siana-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(content)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def evaluate(
    result: Union[Mapping[str, Any], str, "os.PathLike[str]"],
    reference: Union[str, "os.PathLike[str]"],
    *,
    reference_format: Optional[str] = None,
    left_reference: Union[None, str, "os.PathLike[str]"] = None,
    tolerance_s: float = 0.25,
) -> Dict[str, Any]:
    """Compare an analysis with a reference: events, metrics, detection rates.

    The same computation and output as ``siana evaluate ANALYSIS --reference
    REF --json OUT``: events matched one-to-one within ``±tolerance_s``,
    strides matched by their swing, then per event and metric n, RMSE, bias,
    ICC(2,1), ICC(3,1) and Bland–Altman limits, and sensitivity / precision /
    specificity of the detections.

    Args:
        result: what :func:`analyze` returned, or the path of a JSON file
            written by ``siana analyze --json``.
        reference: the reference file: a simulator ``PREFIX.truth.json``
            (exact events and metrics), a pyshoe-vicon ``TRIAL.reference.csv``
            or a gaitmap-walk ``*_foot.reference.csv`` (mocap).
        reference_format: ``"truth"``, ``"pyshoe"`` or ``"gaitmap"``
            (default: told from the file's extension and header).
        left_reference: gaitmap only: the other foot's reference, whose
            landings are the left landings.
        tolerance_s: half-width of the window in which a detected event may
            match a reference event, s.

    Returns:
        The evaluation as a dict, the keys of ``siana evaluate --json``:
        ``reference_format``, ``reference_source``, ``analysis_source``,
        ``settings``, ``events`` (per event kind: counts, matched pairs and
        statistics), ``strides`` (``pairs`` of matched strides,
        ``missed_reference``, ``extra_detected``, ``metrics`` with the
        statistics of each per-stride metric, ``total_distance``),
        ``stride_detection`` and ``step_detection``.

    Raises:
        ValueError: unreadable or malformed files, or bad arguments, with the
            CLI's message.

    Example:
        >>> import siana, tempfile, os, json
        >>> rec = siana.simulate(speed_m_s=3.0, strides=10, seed=1)
        >>> truth = os.path.join(tempfile.mkdtemp(), "run.truth.json")
        >>> with open(truth, "w") as f:
        ...     json.dump(rec["truth"], f)
        >>> ev = siana.evaluate(siana.analyze(rec["data"], preset=rec["preset"]), truth)
        >>> len(ev["strides"]["pairs"]), ev["strides"]["missed_reference"]
        (10, [])
    """
    if isinstance(result, (str, os.PathLike)):
        source = os.fspath(result)
        try:
            with open(source, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ValueError(f"{source}: cannot read: {e.strerror}") from None
    else:
        source = str(result.get("input", {}).get("path", "<result>"))
        text = json.dumps(result)
    out = _native.evaluate_json(
        text,
        source,
        os.fspath(reference),
        reference_format,
        None if left_reference is None else os.fspath(left_reference),
        float(tolerance_s),
    )
    return json.loads(out)


def simulate(
    speed_m_s: float = 3.0,
    strides: int = 20,
    seed: int = 1,
    preset: str = "siana",
    rate_hz: Optional[float] = None,
    mass_kg: float = 70.0,
    *,
    mount_pitch_deg: Optional[float] = None,
    ideal: bool = False,
    impacts: bool = True,
) -> Dict[str, Any]:
    """Simulate a recording with exact truth (the ``siana simulate`` model).

    A rigid foot lands, rolls, pushes off and swings; the IMU's specific
    force and angular rate follow from the motion, with landing vibrations
    and sensor errors (scale, cross-axis, bias, noise, quantisation,
    saturation), a mounting tilt and a standing rest at both ends
    (docs/simulator.md). Deterministic for the same arguments.

    Args:
        speed_m_s: running/walking speed, m/s (about 1 walking to 5 running).
        strides: number of strides.
        seed: seed of every random choice (same seed, same recording).
        preset: units, axes and rate of the output rows (see ``analyze``).
        rate_hz: sample rate, Hz (default: the preset's).
        mass_kg: the runner's mass for the truth's forces, energy and power.
        mount_pitch_deg: pitch of the sensor on the instep, degrees
            (default: the simulator's −10°).
        ideal: a perfect sensor (no errors): isolates the algorithm's error.
        impacts: landing vibrations (``False``: none).

    Returns:
        ``{"data": (n, 6) float64 array in the preset's units (columns
        COLUMNS), "rate_hz": float, "preset": str, "truth": dict}``; ``data``
        equals what ``analyze`` reads from the CSV ``siana simulate`` writes,
        and ``truth`` is its ``PREFIX.truth.json`` (exact events and metrics).

    Raises:
        ValueError: an invalid setting, naming it.

    Example:
        >>> rec = siana.simulate(speed_m_s=1.2, strides=8, preset="pyshoe")
        >>> rec["data"].shape[1], rec["rate_hz"]
        (6, 200.0)
    """
    if strides < 0 or seed < 0:
        raise ValueError("strides and seed must be whole numbers ≥ 0")
    samples, rate, truth = _native.simulate(
        float(speed_m_s),
        int(strides),
        int(seed),
        preset,
        None if rate_hz is None else float(rate_hz),
        float(mass_kg),
        None if mount_pitch_deg is None else float(mount_pitch_deg),
        bool(ideal),
        bool(impacts),
    )
    data = np.frombuffer(samples, dtype=np.float64).reshape(-1, 6).copy()
    return {"data": data, "rate_hz": rate, "preset": preset, "truth": json.loads(truth)}


def _pandas():
    try:
        import pandas
    except ImportError:  # pragma: no cover - exercised only without pandas
        raise ImportError(
            "this function returns a pandas DataFrame: pip install pandas (or siana[pandas])"
        ) from None
    return pandas


def strides_frame(result: Mapping[str, Any]):
    """One row per stride of an ``analyze`` result, as a pandas DataFrame.

    Columns are the ``strides[]`` keys of docs/output.md in their order
    (``index, start_s, end_s, step_time_s, stride_time_s, …, power_w``);
    missing values are NaN. Needs pandas.

    Example:
        >>> r = siana.analyze(siana.simulate(strides=5)["data"])
        >>> df = siana.strides_frame(r)
        >>> len(df), list(df.columns[:3])
        (5, ['index', 'start_s', 'end_s'])
    """
    pd = _pandas()
    strides = list(result["strides"])
    if strides:
        return pd.DataFrame.from_records(strides, columns=list(strides[0].keys()))
    return pd.DataFrame(columns=["index", "start_s", "end_s"])


def events_frame(result: Mapping[str, Any]):
    """The gait events of an ``analyze`` result, one row per event, in time order.

    Columns: ``time_s`` (seconds from the first sample) and ``event``, one of
    ``right_initial_contact`` (D_o, right landing), ``right_toe_off`` (D_f)
    and ``left_initial_contact`` (I_o, left landing felt through the body).
    Needs pandas.

    Example:
        >>> r = siana.analyze(siana.simulate(strides=5)["data"])
        >>> int((siana.events_frame(r)["event"] == "right_initial_contact").sum())
        6
    """
    pd = _pandas()
    rows = [
        (t, key[: -len("_s")])
        for key, times in result["events"].items()
        for t in times
    ]
    rows.sort(key=lambda r: (r[0], r[1]))
    return pd.DataFrame(rows, columns=["time_s", "event"])


def summary_frame(results: Union[Mapping[str, Mapping[str, Any]], Iterable[Mapping[str, Any]]]):
    """One row per recording: the ``summary`` of several ``analyze`` results.

    ``results`` is a mapping name → result (names become the index) or an
    iterable of results (indexed by ``input.path``). Columns are the summary
    keys (``stride_count``, ``distance_m``, ``mean_…``) without ``notes``,
    plus ``method`` and ``samples``. Needs pandas.

    Example:
        >>> runs = {f"{v} m/s": siana.simulate(speed_m_s=v, strides=5) for v in (2.0, 4.0)}
        >>> table = siana.summary_frame({k: siana.analyze(r["data"]) for k, r in runs.items()})
        >>> table["stride_count"].tolist()
        [6, 6]
    """
    pd = _pandas()
    items = results.items() if isinstance(results, Mapping) else (
        (r["input"]["path"], r) for r in results
    )
    names, rows = [], []
    for name, r in items:
        row = {k: v for k, v in r["summary"].items() if k != "notes"}
        row["method"] = r["method"]
        row["samples"] = r["input"]["samples"]
        names.append(name)
        rows.append(row)
    return pd.DataFrame(rows, index=pd.Index(names, name="recording"))
