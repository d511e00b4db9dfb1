"""Parameters, YAML defaults, catalogue and design helpers."""

import dataclasses

from hesa_twin_pkg.core import catalogue
from hesa_twin_pkg.core.design import (coupled_internal_resistance_ohm, DESIGN_FIELDS,
                                       design_matrix, rod_diameter_m)
from hesa_twin_pkg.core.parameters import (load_parameters, parameter_sources, ParameterError,
                                           preset_defaults, PRESET_RESOURCES, save_parameters,
                                           SOURCES, TwinParameters, UNITS)
import numpy as np
import pytest


def test_defaults_load_with_table_iii_values(params):
    assert params.bore_m == 0.0635
    assert params.motor_displacement_m3 == 28e-6
    assert params.gear_ratio == 4.3
    assert params.torque_constant_nm_per_a == 0.242
    assert params.internal_resistance_ohm == 3.9
    assert params.external_resistance_ohm == 20.0
    assert params.hpa_precharge_pressure_pa == 5e5
    assert params.hpa_volume_m3 == 0.16e-3
    assert params.check_valve_slope_pa_s_per_m3 == 3e8
    assert params.damping_bound_ns_per_m == 2.4e4
    assert params.rated_pressure_pa == 21e6


@pytest.mark.parametrize('preset', list(PRESET_RESOURCES))
def test_every_field_has_unit_and_source_in_yaml(preset):
    src = parameter_sources(preset=preset)
    names = {f.name for f in dataclasses.fields(TwinParameters)}
    assert set(src) == names
    for name, entry in src.items():
        assert entry['unit'] == UNITS[name], name
        assert entry['source'] in SOURCES, name
        assert entry.get('reason'), name
        if entry['source'] == 'literature':
            assert entry.get('reference'), name
    assert src['preset']['value'] == preset


def test_overrides_and_replace(params):
    p = load_parameters(external_resistance_ohm=10.0, gear_ratio=8)
    assert p.external_resistance_ohm == 10.0 and p.gear_ratio == 8.0
    q = params.replace(bore_m=0.05)
    assert q.bore_m == 0.05 and params.bore_m == 0.0635
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.bore_m = 1.0


@pytest.mark.parametrize('changes, field', [
    ({'bore_m': 0.0}, 'bore_m'),
    ({'hpa_volume_m3': -1e-4}, 'hpa_volume_m3'),
    ({'motor_mechanical_efficiency': 1.2}, 'motor_mechanical_efficiency'),
    ({'motor_volumetric_efficiency': 0.0}, 'motor_volumetric_efficiency'),
    ({'hpa_precharge_pressure_pa': 6e5}, 'hpa_precharge_pressure_pa'),
    ({'lpa_precharge_pressure_pa': 6e5}, 'lpa_precharge_pressure_pa'),
    ({'min_steps_per_period': 98}, 'min_steps_per_period'),
    ({'gear_ratio': float('nan')}, 'gear_ratio'),
    ({'no_such_field': 1.0}, 'no_such_field'),
    ({'rotor_inertia_kg_m2': 'heavy'}, 'rotor_inertia_kg_m2'),
])
def test_validation_names_the_field(params, changes, field):
    with pytest.raises(ParameterError, match=field):
        params.replace(**changes)
    with pytest.raises(ParameterError, match=field):
        load_parameters(**changes)
    assert issubclass(ParameterError, ValueError)


def test_yaml_unit_mismatch_is_rejected(tmp_path):
    text = (tmp_path / 'p.yaml')
    src = parameter_sources()
    src['bore_m']['unit'] = 'mm'
    import yaml
    text.write_text(yaml.safe_dump(src))
    with pytest.raises(ParameterError, match='bore_m'):
        load_parameters(text)


def test_a_file_that_is_not_yaml_is_refused_in_one_line_naming_where(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('bore_m: 0.05\nexternal_resistance_ohm: [\n')
    with pytest.raises(ParameterError) as refused:
        load_parameters(bad)
    text = str(refused.value)
    assert '\n' not in text, text     # PyYAML's own message is four lines with a caret
    assert text.startswith('%s: not valid YAML: line 3, column 1: ' % bad), text


def test_catalogue_learning_space():
    assert len(catalogue.BORES_M) == 6
    assert len(catalogue.MOTOR_DISPLACEMENTS_M3) == 10
    assert len(catalogue.GEAR_RATIOS) == 81
    assert len(catalogue.TORQUE_CONSTANTS) == 17
    assert catalogue.GEAR_RATIOS[1] == 2.1 and catalogue.GEAR_RATIOS[-1] == 10.0
    assert catalogue.TORQUE_CONSTANTS[1] == 0.165
    g = catalogue.learning_space_grid()
    assert g.shape == (82620, 4)
    assert len(np.unique(g, axis=0)) == 82620
    # documented order: bore slowest, then D_m, then k_t, then n_g fastest
    assert tuple(g[0]) == (0.025, 8e-6, 2.0, 0.160)
    assert tuple(g[1]) == (0.025, 8e-6, 2.1, 0.160)
    assert tuple(g[81]) == (0.025, 8e-6, 2.0, 0.165)
    assert list(catalogue.STUDY_DUTY_CYCLES) == ['C1', 'C2', 'C3', 'C4', 'C5', 'C6']
    assert catalogue.STUDY_DUTY_CYCLES['C5'] == catalogue.DutyCycle(0.010, 5.0)


def test_design_matrix_and_couplings(params):
    assert DESIGN_FIELDS[0] == 'bore_m' and DESIGN_FIELDS[-1] == 'hpa_volume_m3'
    d = design_matrix(params, gear_ratio=[2.0, 3.0], torque_constant_nm_per_a=[0.121, 0.242])
    assert d.shape == (2, 8)
    assert np.allclose(d[:, 4], [3.9 / 4, 3.9])
    assert np.allclose(d[:, 0], params.bore_m)
    d2 = design_matrix(params, n=3, internal_resistance_ohm=1.0)
    assert np.all(d2[:, 4] == 1.0)
    assert coupled_internal_resistance_ohm(0.242, params) == pytest.approx(3.9)
    # 63.5 mm (not an ISO bore) is interpolated between 63 -> 36 and 80 -> 45 mm
    assert rod_diameter_m(0.0635, params) == pytest.approx(0.036 + 0.5 / 17 * 0.009)
    assert rod_diameter_m(0.063, params) == pytest.approx(0.036)
    assert rod_diameter_m(0.045, params) == pytest.approx(0.025)
    assert rod_diameter_m(0.080, params) == pytest.approx(0.045)
    with pytest.raises(ValueError):
        design_matrix(params, no_such=1.0)


def test_rod_table_is_monotone_and_params_are_required(params):
    bores = np.linspace(0.02, 0.1, 400)
    assert np.all(np.diff(rod_diameter_m(bores, params)) >= 0.0)
    with pytest.raises(ParameterError, match='must not decrease'):
        params.replace(rod_table_bores_m=params.rod_table_bores_m + (0.0635,),
                       rod_table_diameters_m=params.rod_table_diameters_m + (0.035,))
    with pytest.raises(TypeError):
        rod_diameter_m(0.05)


def test_presets_and_the_yaml_key(tmp_path):
    study, gear = preset_defaults('study'), preset_defaults('gear-motor')
    assert study.preset == 'study' and gear.preset == 'gear-motor'
    assert gear.motor_slip_coefficient > 0 and study.motor_slip_coefficient == 0
    assert gear.fingerprint() != study.fingerprint()
    f = tmp_path / 'p.yaml'
    f.write_text('preset: gear-motor\nexternal_resistance_ohm: 12.0\n')
    p = load_parameters(f)
    assert p.preset == 'gear-motor' and p.external_resistance_ohm == 12.0
    assert p.motor_slip_coefficient == gear.motor_slip_coefficient
    assert load_parameters(f, preset='gear-motor') == p
    with pytest.raises(ParameterError, match='preset'):
        load_parameters(f, preset='study')
    with pytest.raises(ParameterError, match='no-such'):
        load_parameters(preset='no-such')


def test_three_file_formats_and_unknown_names(tmp_path):
    import yaml
    plain = tmp_path / 'plain.yaml'
    plain.write_text('gear_ratio: 7.5\nrod_table_bores_m: [0.025, 0.08]\n'
                     'rod_table_diameters_m: [0.014, 0.045]\n')
    p = load_parameters(plain)
    assert p.gear_ratio == 7.5 and p.rod_table_bores_m == (0.025, 0.08)
    entries = tmp_path / 'entries.yaml'
    entries.write_text(yaml.safe_dump({'gear_ratio': {'value': 7.5, 'unit': '1',
                                                      'source': 'decision'}}))
    assert load_parameters(entries).gear_ratio == 7.5
    ros = tmp_path / 'ros.yaml'
    ros.write_text(yaml.safe_dump({
        '/**': {'ros__parameters': {'gear_ratio': 3.0, 'use_sim_time': False}},
        '/hesa/twin': {'ros__parameters': {'preset': 'gear-motor', 'gear_ratio': 7.5,
                                           'sample_rate_hz': 100.0}},
        '/hesa/optimizer': {'ros__parameters': {'max_concurrent_jobs': 2}}}))
    q = load_parameters(ros)
    assert q.gear_ratio == 7.5 and q.preset == 'gear-motor'
    short = tmp_path / 'short.yaml'
    short.write_text(yaml.safe_dump({'twin': {'ros__parameters': {'bore_m': 0.05}}}))
    assert load_parameters(short).bore_m == 0.05
    for text in ('no_such_thing: 1.0\n', 'twin:\n  ros__parameters:\n    no_such_thing: 1\n'):
        bad = tmp_path / 'bad.yaml'
        bad.write_text(text)
        with pytest.raises(ParameterError, match='no_such_thing'):
            load_parameters(bad)
    other = tmp_path / 'other.yaml'
    other.write_text(yaml.safe_dump({'/hesa/optimizer': {'ros__parameters': {'x': 1}}}))
    with pytest.raises(ParameterError, match='twin section'):
        load_parameters(other)


@pytest.mark.parametrize('preset', ['study', 'gear-motor'])
def test_save_parameters_round_trips(tmp_path, preset):
    import yaml
    p = load_parameters(preset=preset, external_resistance_ohm=33.0,
                        motor_slip_coefficient=2e-8, rod_table_bores_m=(0.025, 0.09),
                        rod_table_diameters_m=(0.014, 0.05))
    path = save_parameters(p, tmp_path / 'sub' / 'calibrated.yaml', comment='fit of run 7\nrig A')
    text = path.read_text()
    assert text.startswith('# fit of run 7\n# rig A\n')
    data = yaml.safe_load(text)
    section = data['/hesa/twin']['ros__parameters']
    assert section['preset'] == preset and section['external_resistance_ohm'] == 33.0
    assert 'gear_ratio' not in section  # only the values that differ from the preset
    back = load_parameters(path)
    assert back == p and back.fingerprint() == p.fingerprint()
    assert list(tmp_path.joinpath('sub').iterdir()) == [path]  # no temporary file left
    assert save_parameters(preset_defaults(preset), tmp_path / 'd.yaml').exists()
    assert load_parameters(tmp_path / 'd.yaml') == preset_defaults(preset)
