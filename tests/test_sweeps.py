"""Sweeps agree with single runs and keep their grid shape."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from adaptive_audit import (
    Configuration,
    grid_configurations,
    rms_tracking_error,
    simulate,
    sweep,
    sweep_grid,
)


def test_grid_sweep_matches_single_runs(tmp_path):
    base = Configuration(final_time=4.0)
    taus, gammas = [0.05, 0.2], [1.0, 4.0, 16.0]
    result = sweep_grid(base, "hidden", {"actuator_time_constant": taus, "gamma1": gammas},
                        window=1.0, chunk_size=4)
    assert result.shape == (2, 3)
    assert result.theta_hat_final.shape == (2, 3, 2)
    for i, tau in enumerate(taus):
        for j, gamma in enumerate(gammas):
            single = simulate(base.replace(actuator_time_constant=tau, gamma1=gamma), "hidden")
            assert result.rms_error[i, j] == pytest.approx(rms_tracking_error(single), rel=1e-7)
            np.testing.assert_allclose(result.theta_hat_final[i, j], single.theta_hat[-1],
                                       atol=1e-7)
    path = result.write_csv(tmp_path / "sweep.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 6
    assert float(rows[1]["gamma1"]) == 4.0 and float(rows[1]["actuator_time_constant"]) == 0.05
    assert float(rows[1]["rms_error"]) == pytest.approx(result.rms_error[0, 1])


def test_flat_sweep_records_divergence():
    configs = [Configuration(final_time=1.0, x0=2.0, theta2=1.0, gamma1=0.0, gamma2=0.0,
                             reference_amplitude=0.0),
               Configuration(final_time=1.0)]
    result = sweep(configs, "matched", window=0.5)
    assert result.diverged.tolist() == [True, False]
    assert np.isfinite(result.divergence_time[0]) and np.isnan(result.divergence_time[1])


@pytest.mark.parametrize(("axes", "message"), [
    ({}, "`axes` is empty"),
    ({"tau": [0.1]}, "unknown parameter `tau` in `axes`"),
    ({"gamma1": []}, "axis `gamma1` has no values"),
    ({"gamma1": [1.0, -1.0]}, "`gamma1` must be >= 0"),
])
def test_grid_rejects_bad_axes(axes, message):
    with pytest.raises(ValueError, match=message):
        grid_configurations(Configuration(), axes)
