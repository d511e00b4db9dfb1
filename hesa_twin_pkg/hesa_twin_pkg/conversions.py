"""
Conversions between hesa_msgs and the ROS-free twin core, with request validation.

Every service of the graph goes through these functions, so a malformed request is refused
the same way everywhere: a :class:`RequestError` whose message names the bad field.
"""

import math

from hesa_msgs.msg import Evaluation
import numpy as np

from .core.catalogue import DutyCycle, STUDY_DUTY_CYCLES
from .core.design import coupled_internal_resistance_ohm, DESIGN_FIELDS
from .core.validity import Validity


class RequestError(ValueError):
    """A request field is malformed; the message says which and why."""


def design_from_msg(msg, params):
    """
    Return the (8,) SI design vector of a ``hesa_msgs/Design``.

    Fields at 0 take the defaults in ``params``; an internal resistance at 0 is derived from
    the torque constant (the spec's R_i(k_t) coupling). NaN, infinity or a negative value is
    refused.
    """
    row = np.empty(len(DESIGN_FIELDS))
    for i, name in enumerate(DESIGN_FIELDS):
        value = float(getattr(msg, name))
        if not math.isfinite(value):
            raise RequestError('design.%s is %r: it must be a finite number' % (name, value))
        if value < 0.0:
            raise RequestError('design.%s is %g: it must be positive (0 = default)'
                               % (name, value))
        row[i] = value
    for i, name in enumerate(DESIGN_FIELDS):
        if row[i] == 0.0 and name != 'internal_resistance_ohm':
            row[i] = getattr(params, name)
    r_i = DESIGN_FIELDS.index('internal_resistance_ohm')
    if row[r_i] == 0.0:
        k_t = row[DESIGN_FIELDS.index('torque_constant_nm_per_a')]
        row[r_i] = coupled_internal_resistance_ohm(k_t, params)
    return row


def duty_cycle_from_msg(msg):
    """Return ``(name, DutyCycle)`` for a ``hesa_msgs/DutyCycle`` (a study name or Z and f)."""
    if msg.name:
        cycle = STUDY_DUTY_CYCLES.get(msg.name.strip().upper())
        if cycle is None:
            raise RequestError('duty_cycle.name %r is not one of %s (leave it empty to give '
                               'amplitude_m and frequency_hz)'
                               % (msg.name, ', '.join(STUDY_DUTY_CYCLES)))
        return msg.name.strip().upper(), cycle
    try:
        cycle = DutyCycle(float(msg.amplitude_m), float(msg.frequency_hz))
    except ValueError as err:
        raise RequestError('duty_cycle: %s' % err) from None
    return cycle.label, cycle


def evaluation_to_msg(result, i=0, j=0):
    """Fill a ``hesa_msgs/Evaluation`` from entry (i, j) of a core ``BatchResult``."""
    code = int(result.reason[i, j])
    return Evaluation(
        valid=bool(result.valid[i, j]),
        validity_code=code,
        validity_reason='' if code == Validity.OK else Validity.describe(code),
        feasible=bool(result.feasible[i, j]),
        eta_r=float(result.eta_r[i, j]),
        eta_load=float(result.eta_load[i, j]),
        mechanical_energy_j=float(result.e_mech_j[i, j]),
        electrical_energy_j=float(result.e_ele_j[i, j]),
        load_energy_j=float(result.e_load_j[i, j]),
        mechanical_power_w=float(result.p_mech_mean_w[i, j]),
        electrical_power_w=float(result.p_ele_mean_w[i, j]),
        load_power_w=float(result.p_load_mean_w[i, j]),
        peak_damping_ns_per_m=float(result.c_pk_ns_per_m[i, j]),
        equivalent_damping_ns_per_m=float(result.c_eq_ns_per_m[i, j]),
        peak_force_n=float(result.peak_force_n[i, j]),
    )
