"""Vehicle files: shipped vehicles load; bad files give an error naming the bad key."""
import pytest
import yaml

from tailsitter_sim import VehicleConfigError, load_vehicle, shipped_vehicles


def _vbat_dict():
    return load_vehicle("vbat").model_dump()


def test_shipped_vehicles_load():
    assert {"aerosonde", "vbat"} <= set(shipped_vehicles())
    assert load_vehicle("aerosonde").physical.mass == 11.0
    assert load_vehicle("vbat").tailsitter.slipstream.enabled


def test_load_by_path(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(_vbat_dict()))
    assert load_vehicle(path) == load_vehicle("vbat")


def _write(tmp_path, data):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_missing_key_is_named(tmp_path):
    data = _vbat_dict()
    del data["aerodynamics"]["C_La"]
    with pytest.raises(VehicleConfigError, match=r"aerodynamics\.C_La: Field required"):
        load_vehicle(_write(tmp_path, data))


def test_unknown_key_is_named(tmp_path):
    data = _vbat_dict()
    data["geometry"]["span"] = 2.0
    with pytest.raises(VehicleConfigError, match=r"geometry\.span"):
        load_vehicle(_write(tmp_path, data))


@pytest.mark.parametrize("section,key,value", [("physical", "mass", -1.0), ("geometry", "S", "big"),
                                                ("aerodynamics", "C_L0", float("nan"))])
def test_bad_value_is_named(tmp_path, section, key, value):
    data = _vbat_dict()
    data[section][key] = value
    with pytest.raises(VehicleConfigError, match=rf"{section}\.{key}"):
        load_vehicle(_write(tmp_path, data))


def test_unphysical_inertia_is_rejected(tmp_path):
    data = _vbat_dict()
    data["physical"]["Jxz"] = 1.0
    with pytest.raises(VehicleConfigError, match="physical.*Jxz"):
        load_vehicle(_write(tmp_path, data))


def test_missing_file_and_bad_yaml(tmp_path):
    with pytest.raises(VehicleConfigError, match="nope"):
        load_vehicle("nope")
    with pytest.raises(VehicleConfigError, match="not valid YAML"):
        load_vehicle(_write(tmp_path, "physical: [1, 2"))
    with pytest.raises(VehicleConfigError, match="mapping"):
        load_vehicle(_write(tmp_path, "- 1\n- 2\n"))
