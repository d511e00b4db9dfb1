"""Validity reason codes of the twin (an int8 per design-cycle)."""

from enum import IntEnum


class Validity(IntEnum):
    """Why a design-cycle result is (in)valid.  OK = 0; every other code is invalid."""

    OK = 0
    INVALID_DESIGN = 1
    HPA_GAS_EXHAUSTED = 2
    LPA_GAS_EXHAUSTED = 3
    OVERPRESSURE = 4
    NOT_CONVERGED = 5
    NON_FINITE = 6
    TOO_STIFF = 7
    ENERGY_IMBALANCE = 8

    @property
    def sentence(self):
        """A human sentence for reports and logs."""
        return _SENTENCES[self]

    @classmethod
    def describe(cls, code):
        """Sentence for an integer code."""
        return cls(int(code)).sentence


_SENTENCES = {
    Validity.OK: "valid: periodic steady state reached inside the components' limits",
    Validity.INVALID_DESIGN: 'invalid design vector: a non-finite or non-positive size, or an '
                             'HPA pre-charge above the initial circuit pressure',
    Validity.HPA_GAS_EXHAUSTED: "the high-pressure accumulator's gas volume falls below the "
                                'allowed fraction of its installed volume (bottomed out)',
    Validity.LPA_GAS_EXHAUSTED: "the low-pressure accumulator's gas volume falls below the "
                                'allowed fraction of its installed volume (bottomed out)',
    Validity.OVERPRESSURE: 'the highest circuit pressure (HPA gas pressure plus pipeline loss) '
                           "exceeds the components' rated pressure",
    Validity.NOT_CONVERGED: 'the periodic steady state was not reached within the allowed '
                            'number of periods',
    Validity.NON_FINITE: 'the integration produced a non-finite value',
    Validity.TOO_STIFF: 'the design is too stiff for the finest allowed integration grid '
                        '(raise max_grid_refinements)',
    Validity.ENERGY_IMBALANCE: "the period's energy balance does not close to "
                               'energy_balance_tolerance of E_mech: the integration settled on '
                               'an orbit that is not a solution (a grid too coarse for the '
                               'design)',
}
