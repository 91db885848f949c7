"""Learning-curve plots from plain data: smoothing, the band over seeds, the PNG."""

from __future__ import annotations

import numpy as np

from mjinspect.render.curves import CurveSet, Series, band, plot_learning_curves, smooth


def test_smoothing_averages_what_there_is_at_the_start():
    y = np.arange(6, dtype=float)
    assert np.allclose(smooth(y, 3), [0.0, 0.5, 1.0, 2.0, 3.0, 4.0])
    assert smooth(y, 1) is y and smooth(y[:2], 3) is not None


def test_the_band_is_mean_and_sample_std_over_the_shared_range():
    a = (np.array([0.0, 10.0]), np.array([0.0, 10.0]))
    b = (np.array([5.0, 20.0]), np.array([5.0, 20.0]))
    got = band([a, b], points=3)
    assert np.allclose(got.steps, [5.0, 7.5, 10.0])  # where both seeds have steps
    assert np.allclose(got.mean, got.steps) and np.allclose(got.std, 0.0)
    one = band([a], points=2)
    assert np.allclose(one.std, 0.0)


def test_a_plot_is_written_from_plain_data(tmp_path):
    sets = [
        CurveSet(
            label="default (2 seeds)",
            runs=2,
            train=(Series((1, 2, 3), (1.0, 2.0, 3.0)), Series((1, 2, 3), (2.0, 2.0, 2.0))),
            evaluation=(Series((3,), (1.0,)), Series((3,), (2.0,))),
        ),
        # a setting one of whose runs has no evaluations gets no evaluation line
        CurveSet(label="paper (2 seeds)", runs=2, train=(), evaluation=(Series((3,), (1.0,)),)),
    ]
    path = tmp_path / "curves" / "x.png"
    plot_learning_curves(sets, "Env algo", path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
