"""sensors.validation: the model-wide finite rule, regular-file inputs and strict JSON output."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from sensors.errors import InputError
from sensors.rig import CameraSpec, IRSensorModel, Rig
from sensors.validation import check_regular_file, dumps_strict, read_toml, validate


def test_no_schema_field_accepts_nan_or_infinity():
    with pytest.raises(InputError, match=r"r\.toml: pose_m\[2\]: expected a finite number, got inf"):
        validate(Rig, {"pose_m": [0.0, 0.0, math.inf]}, "r.toml")
    with pytest.raises(ValueError, match="finite"):
        IRSensorModel(voltage_noise_v=math.nan)  # constructed in code: pydantic's allow_inf_nan=False
    with pytest.raises(ValueError, match=r"params\.lighting\[0\]\.gain must be a finite number"):
        CameraSpec(name="c", position_m=(0, 0, 1), params={"lighting": [{"t_s": 0.0, "gain": math.nan}]})


def test_adc_reference_must_cover_the_sensor_output():
    IRSensorModel()  # the defaults: 5 V over a sensor that peaks at 2.6 V
    with pytest.raises(ValueError, match="below the sensor's highest output voltage"):
        IRSensorModel(adc_vref_v=2.0)
    with pytest.raises(ValueError, match="no ADC code"):
        IRSensorModel(min_range_m=9.0, max_range_m=12.0, adc_vref_v=1.3, adc_bits=1)


def test_input_files_must_be_regular_and_small(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        read_toml("/dev/zero")
    with pytest.raises(InputError, match="is a directory"):
        read_toml(tmp_path)
    with pytest.raises(InputError, match="file not found"):
        read_toml(tmp_path / "missing.toml")
    big = tmp_path / "big.toml"
    big.write_text("a = 1\n")
    with pytest.raises(InputError, match="above the limit of 3 bytes"):
        check_regular_file(big, max_bytes=3)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):  # opening a FIFO would block forever
        read_toml(fifo)


def test_dumps_strict_never_writes_nan_or_infinity():
    text = dumps_strict({"a": math.nan, "b": [1.0, -math.inf, np.float32("nan"), np.float64(2.5)], "c": "x"})

    def no_constant(name):
        raise AssertionError(name)

    assert json.loads(text, parse_constant=no_constant) == {"a": None, "b": [1.0, None, None, 2.5], "c": "x"}
    assert dumps_strict({"k": 1}, sort_keys=True, indent=1) == json.dumps({"k": 1}, sort_keys=True, indent=1)
