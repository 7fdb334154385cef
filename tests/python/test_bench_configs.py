"""The bench's edited configs: a key given with its section is changed in that section only."""

import re

from roadprofile.bench.accuracy import IDEAL_SENSOR_SPECS, config_with, edited_config
from roadprofile.config import default_config_path


def _value(text: str, section: str, key: str) -> float:
    top = re.search(rf"^{section}:", text, re.M)
    return float(re.compile(rf"^\s*{key}:\s*([-0-9.eE+]+)", re.M).search(text, top.end()).group(1))


def test_a_sections_key_is_changed_there_and_nowhere_else(tmp_path):
    # GIVEN: the gyro's noise density, a key of both the sensors and the simulation sections
    base = open(default_config_path()).read()
    key = "gyro_noise_density_radps_per_rthz"
    # WHEN: the plant's (simulation) figure is set to a tenth
    out = open(edited_config(tmp_path, None, "p.yaml", {f"simulation.{key}": lambda old: old / 10})).read()
    # THEN: the simulation's figure is a tenth, the estimator's datasheet figure is as it was
    assert _value(out, "simulation", key) == _value(base, "simulation", key) / 10
    assert _value(out, "sensors", key) == _value(base, "sensors", key)


def test_the_ideal_rows_describe_ideal_sensors_to_the_estimator_only(tmp_path):
    # GIVEN/WHEN: the config of the bench's ideal rows
    out = open(config_with(tmp_path, None, IDEAL_SENSOR_SPECS)).read()
    base = open(default_config_path()).read()
    # THEN: every datasheet figure of the sensors section is a hundredth of the paper car's, and
    # the plant's own figures (which --ideal turns off) are untouched
    for dotted in IDEAL_SENSOR_SPECS:
        section, key = dotted.split(".")
        assert abs(_value(out, section, key) - _value(base, section, key) / 100) <= 1e-12, dotted
    assert _value(out, "simulation", "gyro_noise_density_radps_per_rthz") == \
        _value(base, "simulation", "gyro_noise_density_radps_per_rthz")
