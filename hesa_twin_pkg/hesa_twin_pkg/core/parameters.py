"""
Typed, immutable parameters of the HESA digital twin.

Every constant of the model (shared/spec/hesa-twin-model.md) is a field of
:class:`TwinParameters`, in SI units (REP-103).  The defaults live in one YAML
file, ``hesa_twin_pkg/core/data/twin_defaults.yaml``, each with its unit and its
source (given by the study, or a decision with its reason).  Load them with
:func:`load_parameters`, override any field by name, and derive variants with
:meth:`TwinParameters.replace`; every construction is validated and a bad value
raises :class:`ParameterError` naming the field.
"""

from dataclasses import asdict, dataclass, fields, replace as dc_replace
from importlib import resources
import math
import os
from pathlib import Path

import yaml

from .errors import ParameterError
from .paths import atomic_output, yaml_error_reason
from .rods import rod_diameter_m

DEFAULTS_RESOURCE = 'data/twin_defaults.yaml'
#: Packaged presets: name -> resource of its overrides ('study' is the defaults file itself).
PRESET_RESOURCES = {'study': None, 'gear-motor': 'data/preset_gear_motor.yaml'}
#: Preset of a parameter set that names none.
DEFAULT_PRESET = 'study'
#: Node names whose section of a ROS parameter file holds the twin's parameters.
ROS_NODE_KEYS = ('/hesa/twin', 'hesa/twin', 'twin', '/twin', '/**')
#: Sources allowed in the YAML (a literature entry also names its ``reference``).
SOURCES = ('study', 'decision', 'literature')

__all__ = ['DEFAULT_PRESET', 'PRESET_RESOURCES', 'ParameterError', 'TwinParameters', 'UNITS',
           'load_parameters', 'parameter_sources', 'preset_defaults', 'save_parameters']


@dataclass(frozen=True)
class TwinParameters:
    """All constants of the twin (SI).  See the YAML file for sources."""

    # cylinder
    bore_m: float
    rod_table_bores_m: tuple
    rod_table_diameters_m: tuple
    # fluid and pipeline
    fluid_kinematic_viscosity_m2_per_s: float
    fluid_density_kg_per_m3: float
    pipe_length_m: float
    pipe_inner_diameter_m: float
    pipe_roughness_m: float
    local_loss_coefficient: float
    local_loss_count: int
    check_valve_slope_pa_s_per_m3: float
    check_valves_in_series: int
    # accumulators
    hpa_precharge_pressure_pa: float
    hpa_volume_m3: float
    lpa_precharge_pressure_pa: float
    lpa_volume_m3: float
    initial_pressure_pa: float
    polytropic_index: float
    # motor, gearbox, generator
    motor_displacement_m3: float
    motor_mechanical_efficiency: float
    motor_volumetric_efficiency: float
    rotor_inertia_kg_m2: float
    gear_ratio: float
    torque_constant_nm_per_a: float
    internal_resistance_ohm: float
    reference_torque_constant_nm_per_a: float
    reference_internal_resistance_ohm: float
    external_resistance_ohm: float
    # constraint, validity, numerics
    damping_bound_ns_per_m: float
    rated_pressure_pa: float
    min_gas_volume_fraction: float
    steady_state_tolerance: float
    max_steady_state_periods: int
    min_steps_per_period: int
    max_step_s: float
    max_step_stiffness: float
    max_grid_refinements: int
    # component loss terms (issue 10; zero, or one for an efficiency, in the study preset)
    motor_slip_coefficient: float = 0.0
    motor_viscous_drag_coefficient: float = 0.0
    motor_friction_coefficient: float = 0.0
    motor_constant_friction_torque_nm: float = 0.0
    gearbox_efficiency: float = 1.0
    gearbox_drag_torque_nm: float = 0.0
    generator_bearing_friction_torque_nm: float = 0.0
    generator_hysteresis_torque_nm: float = 0.0
    generator_eddy_current_coefficient_nm_s_per_rad: float = 0.0
    check_valve_cracking_pressure_pa: float = 0.0
    friction_smoothing_speed_rad_per_s: float = 1.0
    stiffness_check_threshold: float = 0.3
    grid_convergence_tolerance: float = 1e-4
    energy_balance_tolerance: float = 1e-4
    #: the preset these values start from (a label, not part of the fingerprint)
    preset: str = 'study'

    def __post_init__(self):
        _validate(self)

    def replace(self, **changes):
        """Return a validated copy with ``changes`` (field names) applied."""
        _check_names(changes)
        return dc_replace(self, **_coerce(changes))

    def as_dict(self):
        """Return the fields as a plain dict (tuples kept)."""
        return asdict(self)

    @property
    def dynamic_viscosity_pa_s(self):
        """Return mu = rho nu, the oil's dynamic viscosity (Wilson slip and viscous terms)."""
        return self.fluid_density_kg_per_m3 * self.fluid_kinematic_viscosity_m2_per_s

    def fingerprint(self):
        """
        Return a 16-hex digest of every value (the identity of a parameter set).

        Results, memory pools and sweeps record it, so that a result is never mixed with
        one made under other constants (a calibration, a preset, another load).
        """
        import hashlib
        import json
        canonical = json.dumps({k: list(v) if isinstance(v, tuple) else v
                                for k, v in sorted(self.as_dict().items()) if k != 'preset'},
                               sort_keys=True, default=float)
        return hashlib.sha256(canonical.encode()).hexdigest()[:16]

    # derived quantities used by the model --------------------------------
    @property
    def hpa_installed_gas_volume_m3(self):
        """V_H1 = V_H0 (P_H0 / P_i)^(1/r), eq. (2)."""
        return self.hpa_volume_m3 * (
            self.hpa_precharge_pressure_pa / self.initial_pressure_pa) ** (
            1.0 / self.polytropic_index)

    @property
    def lpa_installed_gas_volume_m3(self):
        """V_L1 = V_L0 (P_L0 / P_i)^(1/r), eq. (2)."""
        return self.lpa_volume_m3 * (
            self.lpa_precharge_pressure_pa / self.initial_pressure_pa) ** (
            1.0 / self.polytropic_index)


_INT_FIELDS = ('local_loss_count', 'check_valves_in_series', 'max_steady_state_periods',
               'min_steps_per_period', 'max_grid_refinements')
_TUPLE_FIELDS = ('rod_table_bores_m', 'rod_table_diameters_m')
_FIELD_NAMES = tuple(f.name for f in fields(TwinParameters))

#: SI unit of every field, as written in the YAML file.
UNITS = {
    'bore_m': 'm', 'rod_table_bores_m': 'm', 'rod_table_diameters_m': 'm',
    'fluid_kinematic_viscosity_m2_per_s': 'm^2/s', 'fluid_density_kg_per_m3': 'kg/m^3',
    'pipe_length_m': 'm', 'pipe_inner_diameter_m': 'm', 'pipe_roughness_m': 'm',
    'local_loss_coefficient': '1', 'local_loss_count': '1',
    'check_valve_slope_pa_s_per_m3': 'Pa s/m^3', 'check_valves_in_series': '1',
    'hpa_precharge_pressure_pa': 'Pa', 'hpa_volume_m3': 'm^3',
    'lpa_precharge_pressure_pa': 'Pa', 'lpa_volume_m3': 'm^3',
    'initial_pressure_pa': 'Pa', 'polytropic_index': '1',
    'motor_displacement_m3': 'm^3', 'motor_mechanical_efficiency': '1',
    'motor_volumetric_efficiency': '1', 'rotor_inertia_kg_m2': 'kg m^2', 'gear_ratio': '1',
    'torque_constant_nm_per_a': 'N m/A', 'internal_resistance_ohm': 'Ohm',
    'reference_torque_constant_nm_per_a': 'N m/A', 'reference_internal_resistance_ohm': 'Ohm',
    'external_resistance_ohm': 'Ohm', 'damping_bound_ns_per_m': 'N s/m',
    'rated_pressure_pa': 'Pa', 'min_gas_volume_fraction': '1', 'steady_state_tolerance': '1',
    'max_steady_state_periods': '1', 'min_steps_per_period': '1', 'max_step_s': 's',
    'max_step_stiffness': '1', 'max_grid_refinements': '1',
    'motor_slip_coefficient': '1', 'motor_viscous_drag_coefficient': '1',
    'motor_friction_coefficient': '1', 'motor_constant_friction_torque_nm': 'N m',
    'gearbox_efficiency': '1', 'gearbox_drag_torque_nm': 'N m',
    'generator_bearing_friction_torque_nm': 'N m', 'generator_hysteresis_torque_nm': 'N m',
    'generator_eddy_current_coefficient_nm_s_per_rad': 'N m s/rad',
    'check_valve_cracking_pressure_pa': 'Pa', 'friction_smoothing_speed_rad_per_s': 'rad/s',
    'stiffness_check_threshold': '1', 'grid_convergence_tolerance': '1',
    'energy_balance_tolerance': '1', 'preset': '-',
}

_POSITIVE = (
    'bore_m', 'fluid_kinematic_viscosity_m2_per_s', 'fluid_density_kg_per_m3', 'pipe_length_m',
    'pipe_inner_diameter_m', 'check_valve_slope_pa_s_per_m3', 'hpa_precharge_pressure_pa',
    'hpa_volume_m3', 'lpa_precharge_pressure_pa', 'lpa_volume_m3', 'initial_pressure_pa',
    'polytropic_index', 'motor_displacement_m3', 'rotor_inertia_kg_m2', 'gear_ratio',
    'torque_constant_nm_per_a', 'internal_resistance_ohm', 'reference_torque_constant_nm_per_a',
    'reference_internal_resistance_ohm', 'external_resistance_ohm', 'damping_bound_ns_per_m',
    'rated_pressure_pa', 'steady_state_tolerance', 'max_step_s', 'max_step_stiffness',
    'friction_smoothing_speed_rad_per_s', 'stiffness_check_threshold',
    'grid_convergence_tolerance', 'energy_balance_tolerance',
)
_NON_NEGATIVE = ('pipe_roughness_m', 'local_loss_coefficient', 'local_loss_count',
                 'check_valves_in_series', 'max_grid_refinements', 'motor_slip_coefficient',
                 'motor_viscous_drag_coefficient', 'motor_friction_coefficient',
                 'motor_constant_friction_torque_nm', 'gearbox_drag_torque_nm',
                 'generator_bearing_friction_torque_nm', 'generator_hysteresis_torque_nm',
                 'generator_eddy_current_coefficient_nm_s_per_rad',
                 'check_valve_cracking_pressure_pa')
_UNIT_INTERVAL = ('motor_mechanical_efficiency', 'motor_volumetric_efficiency',
                  'gearbox_efficiency')


def _check_names(values):
    unknown = sorted(set(values) - set(_FIELD_NAMES))
    if unknown:
        raise ParameterError('unknown parameter(s): %s' % ', '.join(unknown))


def _coerce(values):
    out = {}
    for name, value in values.items():
        try:
            if name == 'preset':
                out[name] = _preset_name(value)
            elif name in _TUPLE_FIELDS:
                out[name] = tuple(float(v) for v in value)
            elif name in _INT_FIELDS:
                if float(value) != int(value):
                    raise ParameterError('%s must be an integer, got %r' % (name, value))
                out[name] = int(value)
            else:
                out[name] = float(value)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ParameterError):
                raise
            raise ParameterError('%s: cannot convert %r to a number' % (name, value)) from None
    return out


def _preset_name(value):
    if not isinstance(value, str) or value not in PRESET_RESOURCES:
        raise ParameterError('preset %r is not one of %s' % (value, ', '.join(PRESET_RESOURCES)))
    return value


def _validate(p):
    _preset_name(p.preset)
    for name in _FIELD_NAMES:
        if name == 'preset':
            continue
        value = getattr(p, name)
        values = value if name in _TUPLE_FIELDS else (value,)
        for v in values:
            if not math.isfinite(v):
                raise ParameterError('%s must be finite, got %r' % (name, value))
    for name in _POSITIVE:
        if not getattr(p, name) > 0.0:
            raise ParameterError('%s must be > 0, got %r' % (name, getattr(p, name)))
    for name in _NON_NEGATIVE:
        if getattr(p, name) < 0:
            raise ParameterError('%s must be >= 0, got %r' % (name, getattr(p, name)))
    for name in _UNIT_INTERVAL:
        v = getattr(p, name)
        if not 0.0 < v <= 1.0:
            raise ParameterError('%s must lie in (0, 1], got %r' % (name, v))
    if not 0.0 <= p.min_gas_volume_fraction < 1.0:
        raise ParameterError('min_gas_volume_fraction must lie in [0, 1), got %r'
                             % p.min_gas_volume_fraction)
    if p.steady_state_tolerance >= 1e-2:
        raise ParameterError('steady_state_tolerance must be < 1e-2, got %r'
                             % p.steady_state_tolerance)
    if p.max_steady_state_periods < 1:
        raise ParameterError('max_steady_state_periods must be >= 1, got %r'
                             % p.max_steady_state_periods)
    if p.min_steps_per_period < 8 or p.min_steps_per_period % 4:
        raise ParameterError('min_steps_per_period must be a multiple of 4 and >= 8, got %r'
                             % p.min_steps_per_period)
    if p.hpa_precharge_pressure_pa > p.initial_pressure_pa:
        raise ParameterError(
            'hpa_precharge_pressure_pa (%g Pa) must not exceed initial_pressure_pa (%g Pa): '
            'a pre-charge above the circuit pressure leaves no fluid in the accumulator'
            % (p.hpa_precharge_pressure_pa, p.initial_pressure_pa))
    if p.lpa_precharge_pressure_pa > p.initial_pressure_pa:
        raise ParameterError(
            'lpa_precharge_pressure_pa (%g Pa) must not exceed initial_pressure_pa (%g Pa): '
            'a pre-charge above the circuit pressure leaves no fluid in the accumulator'
            % (p.lpa_precharge_pressure_pa, p.initial_pressure_pa))
    if p.initial_pressure_pa >= p.rated_pressure_pa:
        raise ParameterError('initial_pressure_pa must be below rated_pressure_pa')
    bores, rods = p.rod_table_bores_m, p.rod_table_diameters_m
    if len(bores) != len(rods) or len(bores) < 2:
        raise ParameterError('rod_table_bores_m and rod_table_diameters_m must have the same '
                             'length (>= 2)')
    if any(b <= 0 for b in bores) or any(not 0 < r < b for b, r in zip(bores, rods)):
        raise ParameterError('rod_table_diameters_m must be positive and smaller than their '
                             'bores')
    if len(set(bores)) != len(bores):
        raise ParameterError('rod_table_bores_m has duplicate bores')
    pairs = sorted(zip(bores, rods))
    if any(r1 > r2 for (_, r1), (_, r2) in zip(pairs, pairs[1:])):
        raise ParameterError('rod_table_diameters_m must not decrease with the bore (sorted '
                             'table %s)' % ', '.join('%g->%g' % pr for pr in pairs))
    if p.motor_friction_coefficient >= 1.0:
        raise ParameterError('motor_friction_coefficient must be < 1, got %r'
                             % p.motor_friction_coefficient)
    if not rod_diameter_m(p.bore_m, p) < p.bore_m:
        raise ParameterError('bore_m %g m: interpolated rod diameter is not below the bore'
                             % p.bore_m)


#: Parameters of the twin node that are not model constants (allowed, and skipped, in the
#: twin's section of a ROS parameter file).
ROS_NODE_PARAMETERS = frozenset({'use_sim_time', 'sample_rate_hz', 'real_time_factor',
                                 'publish_period_s', 'max_samples_per_tick',
                                 'max_excitation_samples', 'max_evaluation_designs'})


def _resource_text(resource):
    return resources.files('hesa_twin_pkg.core').joinpath(resource).read_text(encoding='utf-8')


def _entries(data, where):
    """Values of a mapping in the defaults format (value/unit/source) or plain name: value."""
    values = {}
    for name, entry in data.items():
        if isinstance(entry, dict):
            if 'value' not in entry:
                raise ParameterError('%s: entry %s needs value, unit and source' % (where, name))
            if name in UNITS and name != 'preset' and str(entry.get('unit')) != UNITS[name]:
                raise ParameterError('%s: %s has unit %r, expected SI unit %r'
                                     % (where, name, entry.get('unit'), UNITS[name]))
            values[name] = entry['value']
        else:
            values[name] = entry
    return values


def _ros_section(data, where):
    """Return the twin node's parameters of a ROS parameter file (``/**``, then the node's)."""
    values = {}
    found = False
    for key in ('/**',) + tuple(k for k in ROS_NODE_KEYS if k != '/**'):
        section = data.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or not isinstance(section.get('ros__parameters'),
                                                           dict):
            raise ParameterError('%s: section %s has no ros__parameters mapping' % (where, key))
        found = True
        values.update(section['ros__parameters'])
    if not found:
        raise ParameterError('%s: a ROS parameter file without a twin section (%s)'
                             % (where, ', '.join(ROS_NODE_KEYS)))
    return {k: v for k, v in values.items() if k not in ROS_NODE_PARAMETERS}


def _read_values(path):
    """Return ({name: value}, where) from a parameter file of any accepted format."""
    text = Path(path).read_text(encoding='utf-8')
    where = str(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ParameterError('%s: %s' % (where, yaml_error_reason(err))) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ParameterError('%s: expected a mapping of parameters' % where)
    if any(isinstance(v, dict) and 'ros__parameters' in v for v in data.values()):
        return _ros_section(data, where), where
    return _entries(data, where), where


def _packaged_values(preset):
    values = _entries(yaml.safe_load(_resource_text(DEFAULTS_RESOURCE)),
                      'hesa_twin_pkg.core/' + DEFAULTS_RESOURCE)
    resource = PRESET_RESOURCES[_preset_name(preset)]
    if resource is not None:
        over = _entries(yaml.safe_load(_resource_text(resource)),
                        'hesa_twin_pkg.core/' + resource)
        _check_names(over)
        values.update(over)
    values['preset'] = preset
    return values


def _build(values, where):
    missing = [n for n in _FIELD_NAMES if n not in values]
    if missing:
        raise ParameterError('%s: missing parameter(s): %s' % (where, ', '.join(missing)))
    values = _coerce(values)
    order = sorted(range(len(values['rod_table_bores_m'])),
                   key=lambda i: values['rod_table_bores_m'][i])
    if len(values['rod_table_bores_m']) == len(values['rod_table_diameters_m']):
        values['rod_table_bores_m'] = tuple(values['rod_table_bores_m'][i] for i in order)
        values['rod_table_diameters_m'] = tuple(values['rod_table_diameters_m'][i]
                                                for i in order)
    return TwinParameters(**values)


def load_parameters(path=None, preset=None, **overrides):
    """
    Load the twin's parameters: a preset's packaged values, a file over them, then overrides.

    ``path`` (optional) may hold (a) entries in the packaged format (``name: {value, unit,
    source}``), (b) a plain mapping ``name: value`` (SI), or (c) a ROS parameter file, whose
    twin section (``/hesa/twin``, ``twin`` or ``/**`` with ``ros__parameters``) is taken; a
    file need not list every field.  The preset is ``preset`` if given, else the file's
    ``preset`` key, else ``study``; a file naming another preset than ``preset`` is refused.
    ``overrides`` replace fields by name (SI units).  Raises ParameterError on an unknown name
    (named), a unit that is not the field's SI unit, or an invalid value.
    """
    file_values, where = ({}, 'hesa_twin_pkg.core/' + DEFAULTS_RESOURCE)
    if path is not None:
        file_values, where = _read_values(path)
    _check_names(file_values)
    _check_names(overrides)
    file_preset = file_values.pop('preset', None)
    over_preset = overrides.pop('preset', None)
    chosen = preset if preset is not None else over_preset
    if chosen is not None and file_preset is not None and chosen != file_preset:
        raise ParameterError('%s: preset %r in the file, but preset %r was asked for'
                             % (where, file_preset, chosen))
    chosen = chosen or file_preset or DEFAULT_PRESET
    values = _packaged_values(_preset_name(chosen))
    values.update(file_values)
    values.update(overrides)
    return _build(values, where)


def preset_defaults(preset=DEFAULT_PRESET):
    """Return the packaged parameters of a preset (no file, no overrides)."""
    return load_parameters(preset=preset)


def parameter_sources(path=None, preset=None):
    """
    Return {field: {'value', 'unit', 'source', 'reason', ...}} as written in the YAML.

    With ``preset``, the preset file's entries replace the defaults' (``path`` is read as one
    file in the packaged format, as before).
    """
    text = _resource_text(DEFAULTS_RESOURCE) if path is None else Path(path).read_text(
        encoding='utf-8')
    src = yaml.safe_load(text)
    resource = PRESET_RESOURCES.get(preset) if preset else None
    if resource is not None:
        src.update(yaml.safe_load(_resource_text(resource)))
        src['preset'] = dict(src['preset'], value=preset)
    return src


def _yaml_value(value):
    if isinstance(value, tuple):
        return [float(v) for v in value]
    return value


def save_parameters(params, path, comment=''):
    """
    Write ``params`` as a ROS parameter file (atomically: a temporary file, then a rename).

    The file holds ``/hesa/twin: ros__parameters:`` with ``preset`` and the values that differ
    from that preset's packaged defaults, so ``hesa launch --params-file``, ``hesa sweep
    --params`` and :func:`load_parameters` read it back to the same parameters (same
    fingerprint).  ``comment`` (any text) is written as ``#`` lines at the top.  Returns the
    path written.
    """
    if not isinstance(params, TwinParameters):
        raise ParameterError('save_parameters needs TwinParameters, got %r'
                             % type(params).__name__)
    base = preset_defaults(params.preset).as_dict()
    mine = params.as_dict()
    changed = {'preset': params.preset}
    for name in _FIELD_NAMES:
        if name != 'preset' and mine[name] != base[name]:
            changed[name] = _yaml_value(mine[name])
    lines = ['# %s' % line for line in str(comment).splitlines()] if comment else []
    lines.append('# HESA twin parameters (preset %s, fingerprint %s); SI units, see '
                 'docs/twin-model.md' % (params.preset, params.fingerprint()))
    body = yaml.safe_dump({'/hesa/twin': {'ros__parameters': changed}}, sort_keys=False,
                          default_flow_style=False)
    path = Path(path)
    with atomic_output(path) as tmp:
        with open(tmp, 'w', encoding='utf-8') as fh:
            fh.write('\n'.join(lines) + '\n' + body)
            fh.flush()
            os.fsync(fh.fileno())
    return path
