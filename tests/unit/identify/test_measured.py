"""``kutta fit`` on a robot's own log: CSV or npz samples (t, u, omega, tau), no metadata.

The robot is the low-speed sleigh with known parameters, logged at uneven times (a jittery
controller, 0.07 to 0.13 s between samples) with noise on u and omega; the fit resamples the
log to its median step and recovers the parameters to :data:`RECOVERY_RTOL`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from kutta.cli import app
from kutta.errors import ParameterError
from kutta.fileio import save_npz
from kutta.identify.fit import PARAMETER_NAMES, fit_dataset
from kutta.identify.measured import MIN_SAMPLES, load_fit_input, read_log, resample
from kutta.sleigh import STATE_SIZE, SleighParams, advance

#: Relative error allowed on each of m, I, b, c_u, c_w from the noisy, uneven 200 s log.
#: Linear interpolation onto the grid and the torque averaged over each new interval cost
#: about 0.2 % (noise-free); noise of 1e-3 brings c_w's error to 1-2.5 % (seeds 7, 8).
RECOVERY_RTOL = 0.05
#: Deviation of the noise on the logged u and omega [BL/s, rad/s].
NOISE = 1e-3
TRUE = SleighParams.preset("low-speed")

runner = CliRunner()


def _robot_log(
    seed: int = 7, seconds: float = 200.0, noise: float = NOISE
) -> dict[str, np.ndarray]:
    """The sleigh under tau = sin t, the torque held between uneven sample times."""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.07, 0.13, size=int(seconds / 0.1))
    t = np.concatenate([[0.0], np.cumsum(steps)])
    tau = np.sin(t)
    state = np.zeros((1, STATE_SIZE))
    states = [state[0, :2].copy()]
    for k, step in enumerate(steps):
        state = advance(TRUE, state, tau[k : k + 1], float(step), 10)
        states.append(state[0, :2].copy())
    u, omega = np.array(states).T
    u = u + noise * rng.standard_normal(u.shape)
    omega = omega + noise * rng.standard_normal(omega.shape)
    return {"t": t, "u": u, "omega": omega, "tau": tau}


def _write_csv(
    path: Path, log: dict[str, np.ndarray], header: str = "t [s],u [BL/s],omega [rad/s],tau"
) -> Path:
    rows = [header] + [
        ",".join(repr(float(log[name][k])) for name in ("t", "u", "omega", "tau"))
        for k in range(log["t"].size)
    ]
    path.write_text("# robot log\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def robot_log() -> dict[str, np.ndarray]:
    return _robot_log()


def _relative_errors(fitted: SleighParams) -> dict[str, float]:
    return {
        name: abs(getattr(fitted, name) - getattr(TRUE, name)) / getattr(TRUE, name)
        for name in PARAMETER_NAMES
    }


def test_fit_recovers_the_robot_from_an_uneven_noisy_csv_log(
    robot_log: dict[str, np.ndarray], tmp_path: Path
) -> None:
    log = _write_csv(tmp_path / "robot.csv", robot_log)
    out = tmp_path / "fit"
    result = runner.invoke(app, ["fit", str(log), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "resampled by linear interpolation to dt = " in result.stdout
    assert "torque held from each sample to the next" in result.stdout
    document = json.loads((out / "fit.json").read_text(encoding="utf-8"))
    (entry,) = document["fits"]
    preprocessing = entry["metadata"]["preprocessing"]
    assert entry["metadata"]["backend"] == "measured"
    assert preprocessing["resampled"] is True
    assert preprocessing["uniform"] is False
    assert preprocessing["dt_rule"] == "median spacing"
    assert preprocessing["dt"] == pytest.approx(np.median(np.diff(robot_log["t"])))
    assert preprocessing["units"]["u"] == "BL/s"
    assert "zero-order hold" in preprocessing["torque"]
    fitted = SleighParams(**entry["params"])
    errors = _relative_errors(fitted)
    assert max(errors.values()) < RECOVERY_RTOL, errors
    assert {p.name for p in out.iterdir()} == {"params.toml", "fit.json", "fig3a.png", "fig3b.png"}


def test_npz_log_without_metadata_fits_like_the_csv(
    robot_log: dict[str, np.ndarray], tmp_path: Path
) -> None:
    save_npz(tmp_path / "robot.npz", **robot_log)
    from_npz = load_fit_input(tmp_path / "robot.npz")
    from_csv = load_fit_input(_write_csv(tmp_path / "robot.csv", robot_log))
    np.testing.assert_array_equal(from_npz.state, from_csv.state)
    np.testing.assert_array_equal(from_npz.torque, from_csv.torque)
    result = runner.invoke(
        app, ["fit", str(tmp_path / "robot.npz"), "--out", str(tmp_path / "f"), "--json"]
    )
    assert result.exit_code == 0, result.output
    (fit,) = json.loads(result.stdout)["fits"]
    assert fit["preprocessing"]["resampled"] is True
    assert max(_relative_errors(SleighParams(**fit["params"])).values()) < RECOVERY_RTOL


def test_uniform_noise_free_log_is_used_as_it_is() -> None:
    t = 0.1 * np.arange(1001)
    log = {"t": t, "u": np.sin(t), "omega": np.cos(t), "tau": np.sin(2 * t)}
    grid, _u, _omega, torque, record = resample(log["t"], log["u"], log["omega"], log["tau"])
    assert record["resampled"] is False
    assert record["dt"] == pytest.approx(0.1)
    np.testing.assert_allclose(grid, t, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(torque, log["tau"][:-1])


def test_resampled_torque_keeps_the_logged_impulse(robot_log: dict[str, np.ndarray]) -> None:
    grid, _, _, torque, _ = resample(
        robot_log["t"], robot_log["u"], robot_log["omega"], robot_log["tau"]
    )
    t, tau = robot_log["t"], robot_log["tau"]
    inside = t <= grid[-1]
    logged = np.sum(tau[inside][:-1] * np.diff(t[inside]))
    logged += tau[inside][-1] * (grid[-1] - t[inside][-1])
    assert np.sum(torque * np.diff(grid)) == pytest.approx(logged, rel=1e-12)


def test_given_dt_is_used_and_recorded(robot_log: dict[str, np.ndarray], tmp_path: Path) -> None:
    data = load_fit_input(_write_csv(tmp_path / "robot.csv", robot_log), dt=0.2)
    assert data.metadata.dt == 0.2
    assert data.metadata.preprocessing["dt_rule"] == "given (--dt)"
    assert fit_dataset(data).transitions == len(data)


def _short_log() -> dict[str, np.ndarray]:
    return _robot_log(seconds=4.0, noise=0.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,u,omega\n", r"header lacks the column\(s\) tau"),
        ("t,u,omega,tau\n0,1,2\n", "line 2 has 3 fields, the header 4"),
        ("t,u,omega,tau\n0,1,2,3\n0.1,1,x,3\n", r"line 3, column 3 \(omega\): 'x' is not"),
        ("t,u,omega,tau\n0,1,2,nan\n", r"line 2, column 4 \(tau\): 'nan' is not a finite"),
        ("t,u [m/s],omega,tau\n", r"line 1, column 2 \(u\): unit 'm/s'"),
        ("t,u,omega,tau,u\n", r"column\(s\) u twice"),
        ("t,u,1omega,tau\n", r"line 1, column 3: '1omega' is not a column name"),
        ("", "the log is empty"),
    ],
)
def test_malformed_csv_is_refused_by_line_and_column(
    text: str, message: str, tmp_path: Path
) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=message) as caught:
        read_log(path)
    assert str(path) in str(caught.value)


def test_times_that_go_back_are_refused_by_line(tmp_path: Path) -> None:
    log = _short_log()
    log["t"][5] = log["t"][4]
    with pytest.raises(ParameterError, match=r"line 8: t = .* does not come after"):
        read_log(_write_csv(tmp_path / "back.csv", log))  # comment, header: sample 5 on line 8


def test_too_short_a_log_is_refused(tmp_path: Path) -> None:
    log = {name: values[: MIN_SAMPLES - 1] for name, values in _short_log().items()}
    with pytest.raises(ParameterError, match=f"has {MIN_SAMPLES - 1} samples"):
        read_log(_write_csv(tmp_path / "short.csv", log))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("omega"), r"lacks omega \(it has t, tau, u\)"),
        (lambda a: a.update(u=a["u"][:-1]), r"differ in length \(t 41, u 40"),
        (lambda a: a.update(tau=a["tau"].reshape(1, -1)), "array 'tau' must be 1-D"),
        (lambda a: a.update(u=np.where(a["u"] > 0.0, np.inf, a["u"])), "'u' is not finite"),
    ],
)
def test_malformed_npz_is_refused_by_field(change, message, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    arrays = _short_log()
    change(arrays)
    path = tmp_path / "bad.npz"
    save_npz(path, **arrays)
    with pytest.raises(ParameterError, match=message):
        load_fit_input(path)


def test_cli_refuses_a_malformed_log_in_one_line_and_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text("t,u,omega,tau\n0,1,2,3\n0.1,1,oops,3\n", encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(app, ["fit", str(path), "--out", str(out)])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "line 3, column 3 (omega)" in result.stderr
    assert not out.exists()


def test_dt_is_refused_for_a_kutta_data_set(tmp_path: Path) -> None:
    from kutta.identify import make_sleigh_dataset, save_dataset

    save_dataset(tmp_path / "sleigh.npz", make_sleigh_dataset("low-speed", 1.0, 10.0))
    with pytest.raises(ParameterError, match="--dt applies to measured logs"):
        load_fit_input(tmp_path / "sleigh.npz", dt=0.1)
    assert load_fit_input(tmp_path / "sleigh.npz").metadata.preprocessing == {}
