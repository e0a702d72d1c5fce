"""session.yaml schema: valid manifests load, every problem is one error naming file and key."""

from __future__ import annotations

import copy

import pytest
import yaml

from ingest.errors import ManifestError
from ingest.manifest import Manifest, load_manifest, load_protocol_spec

# The `sma_wire` example of DESIGN.md, as a Python value to change one key at a time.
WIRE = {
    "session": "wire-bias-450mA",
    "device": "sma_wire",
    "ambient_c": 23.0,
    "geometry": {
        "wire": {"diameter_m": 2.54e-4, "length_m": 0.10},
        "load": {"kind": "bias_spring", "stiffness_n_per_m": 150.0, "preload_n": 3.0},
    },
    "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.45], [6.0, 0.0]]},
    "sensors": {
        "logger": {
            "file": "log.csv",
            "format": "csv",
            "time": {"column": "t_s", "unit": "s"},
            "channels": {
                "displacement": {"column": "x_mm", "unit": "mm"},
                "temperature": {"column": "T_C", "unit": "degC"},
            },
        }
    },
}


def write_manifest(tmp_path, manifest: dict | str, files=("log.csv",)):
    for name in files:
        (tmp_path / name).write_text("t_s,x_mm,T_C\n0,1,23\n1,2,24\n", encoding="utf-8")
    path = tmp_path / "session.yaml"
    text = manifest if isinstance(manifest, str) else yaml.safe_dump(manifest, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    return path


def changed(change) -> dict:
    manifest = copy.deepcopy(WIRE)
    change(manifest)
    return manifest


def logger(manifest: dict) -> dict:
    return manifest["sensors"]["logger"]


def error_of(tmp_path, manifest: dict | str, files=("log.csv",)) -> ManifestError:
    path = write_manifest(tmp_path, manifest, files)
    with pytest.raises(ManifestError) as caught:
        load_manifest(path)
    assert str(caught.value).startswith(str(path))
    assert "\n" not in str(caught.value)
    return caught.value


def test_design_example_loads(tmp_path):
    manifest = load_manifest(write_manifest(tmp_path, WIRE))
    assert isinstance(manifest, Manifest)
    assert manifest.session == "wire-bias-450mA"
    assert manifest.geometry["wire"]["diameter_m"] == 2.54e-4
    sensor = manifest.sensors["logger"]
    assert sensor.delimiter == ","
    assert sensor.channels["displacement"].unit == "mm"
    assert manifest.protocol.steps == [[0.0, 0.0], [1.0, 0.45], [6.0, 0.0]]
    with pytest.raises(ValueError, match="frozen"):
        manifest.session = "other"


def test_unknown_top_level_key_lists_allowed_keys(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(sesion="x")))
    assert error.key == "sesion"
    assert error.problem.startswith(
        "unknown key (did you mean 'session'?); expected one of: session, device, ambient_c"
    )


def test_unknown_nested_key_is_named_by_its_dotted_path(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(chanels={})))
    assert error.key == "sensors.logger.chanels"
    assert "expected one of: file, format, delimiter" in error.problem
    assert "channels" in error.problem


def test_missing_required_key(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.pop("ambient_c")))
    assert (error.key, error.problem) == ("ambient_c", "required key is missing")


def test_wrong_type_says_expected_and_found(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(ambient_c="warm")))
    assert (error.key, error.problem) == ("ambient_c", "expected a number, found text 'warm'")


def test_unknown_channel_lists_canonical_names(tmp_path):
    error = error_of(
        tmp_path,
        changed(lambda m: logger(m)["channels"].update(force_N={"column": "F", "unit": "N"})),
    )
    assert error.key == "sensors.logger.channels.force_N"
    assert "unknown channel; expected one of: current, voltage" in error.problem


def test_unit_of_wrong_dimension_names_channel_key(tmp_path):
    error = error_of(
        tmp_path, changed(lambda m: logger(m)["channels"]["displacement"].update(unit="V"))
    )
    assert error.key == "sensors.logger.channels.displacement.unit"
    assert "unit 'V' is a voltage unit, not a length unit" in error.problem


def test_any_raw_unit_is_allowed_with_a_scale(tmp_path):
    manifest = load_manifest(
        write_manifest(
            tmp_path,
            changed(lambda m: logger(m)["channels"]["displacement"].update(unit="V", scale=0.002)),
        )
    )
    assert manifest.sensors["logger"].channels["displacement"].scale == 0.002


def test_offset_without_scale_is_refused(tmp_path):
    error = error_of(
        tmp_path, changed(lambda m: logger(m)["channels"]["displacement"].update(offset=1.0))
    )
    assert error.key == "sensors.logger.channels.displacement.offset"


def test_missing_raw_file_names_key_and_filename(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(file="missing.csv")))
    assert error.key == "sensors.logger.file"
    assert "missing.csv" in error.problem


def test_unsupported_format_is_named_before_its_other_keys(tmp_path):
    scope = {"file": "log.csv", "format": "hdf5", "dataset": "/ch1"}
    error = error_of(tmp_path, changed(lambda m: m["sensors"].update(scope=scope)))
    assert error.key == "sensors.scope.format"
    assert error.problem == (
        "format 'hdf5' is not supported yet; supported: csv, tsv, graphtec-gl, mts, lvm, fluke, "
        "xlsx, tdms, mcap, mat, video"
    )


def test_tsv_defaults_to_a_tab_delimiter(tmp_path):
    manifest = load_manifest(
        write_manifest(tmp_path, changed(lambda m: logger(m).update(format="tsv")))
    )
    assert manifest.sensors["logger"].delimiter == "\t"


def test_sync_auto_needs_a_recorded_protocol_channel(tmp_path):
    # The logger records displacement and temperature, not the protocol's current.
    error = error_of(tmp_path, changed(lambda m: m.update(sync={"logger": "auto"})))
    assert error.key == "sync.logger"
    assert "records none" in error.problem and "current" in error.problem


def test_sync_mode_must_be_known(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(sync={"logger": "trigger"})))
    assert error.key == "sync.logger"
    assert "auto, start_time" in error.problem


def test_sync_key_must_be_a_sensor(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(sync={"camera": 0.25})))
    assert error.key == "sync.camera"
    assert "'camera' is not a sensor; sensors: logger" in error.problem


def test_steps_must_increase_in_time(tmp_path):
    steps = [[0.0, 0.0], [2.0, 0.45], [1.0, 0.0]]
    error = error_of(tmp_path, changed(lambda m: m["protocol"].update(steps=steps)))
    assert error.key == "protocol.steps.2"
    assert "step 2 at 1.0 s does not follow step 1 at 2.0 s" in error.problem


def test_protocol_unit_must_fit_its_kind(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m["protocol"].update(unit="V")))
    assert error.key == "protocol.unit"


def test_multi_input_protocol_must_not_be_empty(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(protocol={"inputs": {}})))
    assert error.key == "protocol.inputs"
    assert error.problem == "must not be empty"


def test_multi_input_protocol_with_a_recorded_channel_loads(tmp_path):
    protocol = {
        "inputs": {
            "temperature": {"channel": "temperature"},
            "stress": {"kind": "stress", "unit": "Pa", "steps": [[0, 1.0e8]]},
        }
    }
    manifest = load_manifest(
        write_manifest(tmp_path, changed(lambda m: m.update(protocol=protocol)))
    )
    assert manifest.protocol.inputs["temperature"].channel == "temperature"
    assert manifest.protocol.inputs["stress"].steps == [[0.0, 1.0e8]]


def test_recorded_input_must_be_a_recorded_channel(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m.update(protocol={"channel": "current"})))
    assert error.key == "protocol.channel"
    assert "no sensor records channel 'current'" in error.problem


def test_inputs_error_names_the_input(tmp_path):
    protocol = {"inputs": {"stress": {"kind": "stress", "unit": "degC", "steps": [[0, 1.0]]}}}
    error = error_of(tmp_path, changed(lambda m: m.update(protocol=protocol)))
    assert error.key == "protocol.inputs.stress.unit"


def test_a_channel_from_two_sensors_names_both(tmp_path):
    second = {
        "file": "log.csv",
        "format": "csv",
        "time": {"rate_hz": 10.0},
        "channels": {"temperature": {"column": "T_C", "unit": "degC"}},
    }
    error = error_of(tmp_path, changed(lambda m: m["sensors"].update(thermo=second)))
    assert error.key == "sensors.thermo.channels.temperature"
    assert "sensors 'logger' and 'thermo'" in error.problem


def test_time_needs_exactly_one_source(tmp_path):
    both = {"column": "t_s", "unit": "s", "rate_hz": 100.0}
    error = error_of(tmp_path, changed(lambda m: logger(m).update(time=both)))
    assert error.key == "sensors.logger.time"


def test_yaml_syntax_error_names_the_line(tmp_path):
    error = error_of(tmp_path, "session: a\nsensors:\n  logger: {file: x\n  b: 2\n")
    assert error.key is None
    assert error.problem.startswith("line 4, column 4: invalid YAML")


def test_a_key_given_twice_is_an_error(tmp_path):
    error = error_of(tmp_path, yaml.safe_dump(WIRE, sort_keys=False) + "session: again\n")
    assert "duplicate key 'session'" in error.problem


def test_dimensionless_unit_written_as_number_is_accepted(tmp_path):
    # YAML reads `unit: 1` as the integer 1; it means the dimensionless unit "1".
    manifest = load_manifest(
        write_manifest(
            tmp_path,
            changed(lambda m: logger(m)["channels"].update(strain={"column": "x_mm", "unit": 1})),
        )
    )
    assert manifest.sensors["logger"].channels["strain"].unit == "1"


def test_protocol_yaml_errors_name_the_top_level_key(tmp_path):
    path = tmp_path / "proto.yaml"
    path.write_text("kind: current\nunit: A\nsteps: [[0, 0], [0, 1]]\n", encoding="utf-8")
    with pytest.raises(ManifestError) as caught:
        load_protocol_spec(path)
    assert caught.value.key == "steps.1"
    assert caught.value.path == str(path)


def test_exponent_without_a_dot_is_a_number(tmp_path):
    # PyYAML (YAML 1.1) reads `1e-3` as text; the manifest means the number 0.001.
    manifest = changed(lambda m: logger(m)["channels"]["displacement"].update(sigma="SIGMA"))
    text = yaml.safe_dump(manifest, sort_keys=False).replace("SIGMA", "1e-3")
    loaded = load_manifest(write_manifest(tmp_path, text))
    assert loaded.sensors["logger"].channels["displacement"].sigma == 0.001


def test_unknown_key_in_protocol_lists_protocol_keys(tmp_path):
    error = error_of(tmp_path, changed(lambda m: m["protocol"].update(stepz=[])))
    assert error.key == "protocol.stepz"
    assert error.problem == (
        "unknown key (did you mean 'steps'?); expected one of: kind, unit, steps, file, column, time, delimiter, channel, inputs"
    )


def test_protocol_file_must_exist(tmp_path):
    protocol = {
        "kind": "current",
        "unit": "A",
        "file": "supply.csv",
        "column": "I_A",
        "time": {"column": "t_s", "unit": "s"},
    }
    error = error_of(tmp_path, changed(lambda m: m.update(protocol=protocol)))
    assert error.key == "protocol.file"
    assert "supply.csv" in error.problem


def test_bridge_on_curvature_needs_its_distance(tmp_path):
    bridge = {"type": "half", "gauge_factor": 2.1, "excitation_v": 5.0}
    error = error_of(tmp_path, changed(lambda m: logger(m)["channels"].update(
        curvature={"column": "x_mm", "unit": "mV", "bridge": bridge})))  # fmt: skip
    assert error.key == "sensors.logger.channels.curvature.bridge.distance_m"


def test_bridge_reads_volts(tmp_path):
    bridge = {"type": "full", "gauge_factor": 2.0, "excitation_v": 5.0}
    error = error_of(tmp_path, changed(lambda m: logger(m)["channels"].update(
        strain={"column": "x_mm", "unit": "mm", "bridge": bridge})))  # fmt: skip
    assert error.key == "sensors.logger.channels.strain.unit"
    assert "(a bridge reads volts)" in error.problem


def test_scale_and_bridge_are_exclusive(tmp_path):
    bridge = {"type": "full", "gauge_factor": 2.0, "excitation_v": 5.0}
    error = error_of(tmp_path, changed(lambda m: logger(m)["channels"].update(
        strain={"column": "x_mm", "unit": "V", "scale": 2.0, "bridge": bridge})))  # fmt: skip
    assert error.problem == "give one of scale, calibration or bridge, not scale and bridge"


def test_tare_reference_must_be_a_channel_of_the_sensor(tmp_path):
    tare = {"at": "max", "of": "current"}
    error = error_of(tmp_path, changed(lambda m: logger(m)["channels"]["displacement"].update(
        tare=tare)))  # fmt: skip
    assert error.key == "sensors.logger.channels.displacement.tare.of"


def test_tare_window_must_be_ordered(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m)["channels"]["displacement"].update(
        tare={"window": [2.0, 1.0]})))  # fmt: skip
    assert error.key == "sensors.logger.channels.displacement.tare.window"


def test_formats_with_their_own_time_refuse_a_time_key(tmp_path):
    bag = {"file": "log.csv", "format": "mcap", "time": {"rate_hz": 10},
           "channels": {"current": {"column": "/supply:i", "unit": "A"}}}  # fmt: skip
    error = error_of(tmp_path, changed(lambda m: m["sensors"].update(bag=bag)))
    assert error.key == "sensors.bag.time"
    assert error.problem == "format 'mcap' carries its own time axis; remove time"


def channel_of(change) -> dict:
    """WIRE with the displacement channel changed by ``change``."""
    return changed(lambda m: change(logger(m)["channels"]["displacement"]))


def test_position_and_column_are_exclusive(tmp_path):
    error = error_of(tmp_path, channel_of(lambda c: c.update(position=2)))
    assert error.key == "sensors.logger.channels.displacement.position"
    assert error.problem == "give column or position, not both"


def test_a_channel_needs_a_column_or_a_position(tmp_path):
    error = error_of(tmp_path, channel_of(lambda c: c.pop("column")))
    assert error.key == "sensors.logger.channels.displacement.column"
    assert error.problem == "required key is missing (column: NAME or position: N)"


@pytest.mark.parametrize("bad", [0, -1, "i", 1.5])
def test_position_is_a_whole_number_from_one(tmp_path, bad):
    error = error_of(tmp_path, channel_of(lambda c: (c.pop("column"), c.update(position=bad))))
    assert error.key.startswith("sensors.logger.channels.displacement.position")


def test_a_column_letter_is_for_xlsx_only(tmp_path):
    error = error_of(tmp_path, channel_of(lambda c: (c.pop("column"), c.update(position="B"))))
    assert error.key == "sensors.logger.channels.displacement.position"
    assert error.problem == "a column letter is for xlsx; expected a number >= 1, found 'B'"


def test_position_is_refused_by_formats_that_name_their_columns(tmp_path):
    def mts(m):
        logger(m).update(format="mts")
        logger(m)["time"] = {"position": 1, "unit": "s"}
        logger(m)["channels"]["displacement"] = {"column": "x_mm", "unit": "mm"}

    error = error_of(tmp_path, changed(mts))
    assert error.key == "sensors.logger.time.position"
    assert error.problem.startswith("format 'mts' names its columns; position is for csv, tsv")


def test_a_position_written_as_a_column_name_is_refused(tmp_path):
    error = error_of(tmp_path, channel_of(lambda c: c.update(column="position 3")))
    assert error.key == "sensors.logger.channels.displacement.column"
    assert error.problem == "write position: 3 instead"


def test_a_headerless_file_has_no_units_row(tmp_path):
    def headerless(m):
        logger(m).update(units_row=True, time={"position": 1, "unit": "s"})
        for spec, position in zip(logger(m)["channels"].values(), (2, 3), strict=True):
            spec.pop("column")
            spec["position"] = position

    error = error_of(tmp_path, changed(headerless))
    assert error.key == "sensors.logger.units_row"


def test_time_by_position_and_resolution_load(tmp_path):
    time = {"position": 1, "unit": "h", "resolution": 0.001}
    manifest = load_manifest(
        write_manifest(tmp_path, changed(lambda m: logger(m).update(time=time)))
    )
    assert manifest.sensors["logger"].time.locator == "position 1"
    assert manifest.sensors["logger"].locators == ["position 1", "x_mm", "T_C"]


def test_resolution_needs_a_time_column(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(
        time={"rate_hz": 10.0, "resolution": 0.1})))  # fmt: skip
    assert error.key == "sensors.logger.time.resolution"


@pytest.mark.parametrize("rows", [[5, 2], [1], [0, 3]])
def test_rows_are_an_ordered_pair_from_one(tmp_path, rows):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(rows=rows)))
    assert error.key.startswith("sensors.logger.rows")


def test_rows_and_duplicates_are_refused_for_formats_with_their_own_time(tmp_path):
    def tdms(key, value):
        def change(m):
            logger(m).update(format="tdms", **{key: value})
            logger(m).pop("time")

        return change

    error = error_of(tmp_path, changed(tdms("rows", [1, 2])))
    assert error.key == "sensors.logger.rows"
    assert "crop it with the session's window: [t_start, t_end]" in error.problem
    error = error_of(tmp_path, changed(tdms("duplicates", "drop")))
    assert error.key == "sensors.logger.duplicates"


def test_duplicates_drop_needs_a_time_column(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(
        duplicates="drop", time={"rate_hz": 10.0})))  # fmt: skip
    assert error.key == "sensors.logger.duplicates"


def test_duplicates_takes_drop_or_first(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(duplicates="keep")))
    assert error.key == "sensors.logger.duplicates"
    assert error.problem == "expected one of 'drop' or 'first', found text 'keep'"


@pytest.mark.parametrize("window", [[5.0, 1.0], [1.0], [0.0, 0.0]])
def test_window_is_an_ordered_pair(tmp_path, window):
    error = error_of(tmp_path, changed(lambda m: m.update(window=window)))
    assert error.key == "window"
    assert error.problem.startswith("expected [t_start, t_end] in s (session time, after sync)")


def test_skip_rows_is_an_xlsx_option(tmp_path):
    error = error_of(tmp_path, changed(lambda m: logger(m).update(skip_rows=1)))
    assert error.key == "sensors.logger.skip_rows"
    assert error.problem.startswith("not an option of format 'csv'")


def test_group_and_channel_name_a_tdms_channel_only(tmp_path):
    error = error_of(
        tmp_path, channel_of(lambda c: c.update(column={"group": "g", "channel": "c"}))
    )
    assert error.key == "sensors.logger.channels.displacement"
    assert error.problem == "{group, channel} names a TDMS channel; expected text"
