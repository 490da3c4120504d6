"""The per-state RMS after warm-up."""
import numpy as np
import pytest

from tailsitter_wnn_id.evaluation import format_table, rms_after_warmup


def test_rms_uses_only_samples_after_warmup():
    t = np.arange(10) * 0.5
    y = np.zeros((10, 12))
    y_hat = np.zeros((10, 12))
    y_hat[:4] = 100.0  # warm-up transient, t < 2 s
    y_hat[4:, 9] = np.array([3.0, -3.0, 3.0, -3.0, 3.0, -3.0])
    rms = rms_after_warmup(t, y, y_hat, warmup_s=2.0)
    assert rms["phi"] == pytest.approx(3.0) and rms["theta"] == 0.0 and list(rms)[0] == "pn"


def test_rms_rejects_bad_shapes_and_empty_windows():
    with pytest.raises(ValueError, match="y_hat"):
        rms_after_warmup(np.arange(3), np.zeros((3, 12)), np.zeros((3, 11)), 0.0)
    with pytest.raises(ValueError, match="warmup_s"):
        rms_after_warmup(np.arange(3), np.zeros((3, 12)), np.zeros((3, 12)), 5.0)


def test_table_has_the_paper_row():
    row = {s: 0.01 for s in "pn pe pd u v w p q r phi theta psi".split()}
    table = format_table({"wnn": row})
    assert "wnn" in table and "0.226" in table and "0.103" in table and "0.083" in table
