"""
Batched periodic-steady-state evaluation: N designs x M duty cycles in one call.

Numerical method (why it is fast and exact enough)
--------------------------------------------------
* The excitation is prescribed, so everything that depends only on the bore and
  the cycle (A_out, |Q_p|, the pipeline loss dP_f and its energy) is computed
  once per (bore, cycle) with numpy and shared by every design.
* Only the state (V_h, Q_m) is integrated, by classic fixed-step RK4 on a grid
  of N steps per period (N a multiple of 4, so the stroke reversals, where
  |v_p| and A_out are not smooth, are grid nodes and every step sees a smooth
  right-hand side; h <= max_step_s keeps h well below the shaft time constant
  J_g R / k_t^2).  A fixed grid makes every design cost the same, vectorizes
  across designs and lets the energies be integrated by the same quadrature as
  the state, so the energy balance closes to the integrator's accuracy.
* The periodic steady state is found by Newton shooting on the period map: the
  2x2 monodromy matrix is the exact derivative of the discrete RK4 map
  (variational equations integrated by the same stages), so Newton converges
  quadratically: 2 or 3 periods in all (mean 2.3 over the learning space x six
  cycles), also at 0.5 Hz where the accumulator time constant reaches 2.5 s and
  a plain warm-up from rest needs ~15 periods.  First guess: the periodic
  solution of the model linearized about the quasi-static state (12 harmonics
  of the excitation, a 2x2 complex solve per harmonic); the quasi-static state
  is exact in the mean: averaging the Q_m equation over a steady period gives
  mean(dP_m) = (b / a) mean|Q_p|.  The same identity screens, without
  integrating, designs whose mean pressure already exceeds the rating.  Close
  to the fixed point the last period skips its variational equations.
* The kernel is numba (``@njit(parallel=True, cache=True)``), prange over the
  designs.  numba rather than numpy vectorization because Newton iterations
  differ per design and the per-step work is scalar (two powers per stage);
  scipy's solve_ivp in a per-design loop is ~2,400 times slower at equal
  accuracy (benchmarks/twin_throughput.py).  Warm starts from the neighbouring
  design were tried and were slower than the linearized guess.
* A design stiffer than its grid (h times the spectral radius of the
  (V_h, Q_m) Jacobian above ``max_step_stiffness``: tiny accumulators, or
  nearly exhausted HPA gas where c_pk is most sensitive; 1-3 % of the learning
  space on C2-C4) is re-solved on a grid refined by 2, 4, ... up to
  2^max_grid_refinements.
* Designs a little below that limit (above ``stiffness_check_threshold``) are checked for
  grid convergence: re-solved on the doubled grid, the finer solution is taken (and checked
  again) when c_pk or eta_r moves by more than ``grid_convergence_tolerance``.
* Component losses (issue 10: Wilson slip and torque terms, gearbox, generator friction
  and iron loss, check-valve cracking) are separate named terms; with the ``study`` preset
  they vanish and the equations are the study's, operation for operation.
* Invalid designs (emptied accumulator, over-pressure, no steady state,
  non-finite values, bad inputs) are flagged by a :class:`Validity` code; their
  metrics are 0, never NaN.  A result whose period energy balance does not close to
  ``energy_balance_tolerance`` of E_mech is flagged ENERGY_IMBALANCE: the integration made
  up an orbit (the stiffness guard is the first line against it, this the last).
"""

from dataclasses import dataclass, fields
import math
import threading

import numpy as np

from . import kernel as K
from .catalogue import cycles_array
from .physics import (active_area_m2, check_valve_cracking_pa, pipe_loss_terms,
                      piston_area_m2, simpson_weights, sine_stage_points, steps_per_period)
from .rods import rod_diameter_m
from .validity import Validity

#: metrics of a BatchResult, name -> unit
METRICS = {
    'eta_r': '1', 'eta_load': '1', 'e_mech_j': 'J', 'e_ele_j': 'J', 'e_load_j': 'J',
    'p_mech_mean_w': 'W', 'p_ele_mean_w': 'W', 'p_load_mean_w': 'W',
    'c_pk_ns_per_m': 'N s/m', 'c_eq_ns_per_m': 'N s/m', 'peak_force_n': 'N',
}

#: energy-balance terms over the measured period (J), see energy_balance()
#: harmonics of the excitation used by the linearized first guess of the shooting
N_HARMONICS = 12

BALANCE_TERMS = (
    'e_ele_j', 'e_motor_volumetric_loss_j', 'e_motor_slip_loss_j', 'e_motor_mechanical_loss_j',
    'e_motor_friction_loss_j', 'e_motor_viscous_loss_j', 'e_motor_coulomb_loss_j',
    'e_gearbox_loss_j', 'e_gearbox_drag_loss_j', 'e_generator_bearing_loss_j',
    'e_generator_hysteresis_loss_j', 'e_generator_eddy_loss_j',
    'e_pipe_friction_j', 'e_local_loss_j', 'e_check_valve_loss_j',
    'e_check_valve_cracking_loss_j', 'e_rotor_kinetic_change_j', 'e_gas_energy_change_j',
    'e_lpa_rod_work_j',
)

#: the dissipative terms of BALANCE_TERMS (each >= 0)
LOSS_TERMS = tuple(n for n in BALANCE_TERMS
                   if n not in ('e_ele_j', 'e_rotor_kinetic_change_j', 'e_gas_energy_change_j',
                                'e_lpa_rod_work_j'))


@dataclass
class BatchResult:
    """(N, M) arrays, one row per design, one column per duty cycle."""

    eta_r: np.ndarray
    eta_load: np.ndarray
    e_mech_j: np.ndarray
    e_ele_j: np.ndarray
    e_load_j: np.ndarray
    p_mech_mean_w: np.ndarray
    p_ele_mean_w: np.ndarray
    p_load_mean_w: np.ndarray
    c_pk_ns_per_m: np.ndarray
    c_eq_ns_per_m: np.ndarray
    peak_force_n: np.ndarray
    feasible: np.ndarray
    valid: np.ndarray
    reason: np.ndarray
    # diagnostics and energy-balance terms (J over the measured period)
    e_motor_volumetric_loss_j: np.ndarray = None
    e_motor_mechanical_loss_j: np.ndarray = None
    e_pipe_friction_j: np.ndarray = None
    e_local_loss_j: np.ndarray = None
    e_check_valve_loss_j: np.ndarray = None
    e_motor_slip_loss_j: np.ndarray = None
    e_motor_friction_loss_j: np.ndarray = None
    e_motor_viscous_loss_j: np.ndarray = None
    e_motor_coulomb_loss_j: np.ndarray = None
    e_gearbox_loss_j: np.ndarray = None
    e_gearbox_drag_loss_j: np.ndarray = None
    e_generator_bearing_loss_j: np.ndarray = None
    e_generator_hysteresis_loss_j: np.ndarray = None
    e_generator_eddy_loss_j: np.ndarray = None
    e_check_valve_cracking_loss_j: np.ndarray = None
    e_rotor_kinetic_change_j: np.ndarray = None
    e_gas_energy_change_j: np.ndarray = None
    e_lpa_rod_work_j: np.ndarray = None
    step_stiffness: np.ndarray = None
    max_pressure_pa: np.ndarray = None
    min_hpa_gas_fraction: np.ndarray = None
    min_lpa_gas_fraction: np.ndarray = None
    periods: np.ndarray = None
    steady_residual: np.ndarray = None
    v_h_start_m3: np.ndarray = None
    q_m_start_m3_per_s: np.ndarray = None
    v_h_end_m3: np.ndarray = None
    q_m_end_m3_per_s: np.ndarray = None
    cycles: np.ndarray = None

    @property
    def shape(self):
        return self.eta_r.shape

    def reason_text(self, i, m):
        return Validity.describe(self.reason[i, m])

    def energy_residual(self):
        """(E_mech + E_lpa_rod) - (E_ele + losses + storage changes), relative to E_mech."""
        return balance_residual(lambda name: getattr(self, name))


def balance_residual(term):
    """
    Return the period energy balance's residual relative to |E_mech| (absolute where it is 0).

    ``term(name)`` gives the array of a BatchResult field: E_mech and the LPA rod's work go
    in, E_ele, the named losses and the storage changes (BALANCE_TERMS) come out.
    """
    rhs = sum(term(n) for n in BALANCE_TERMS if n != 'e_lpa_rod_work_j')
    e_mech = term('e_mech_j')
    scale = np.where(np.abs(e_mech) > 0.0, np.abs(e_mech), 1.0)
    return (e_mech + term('e_lpa_rod_work_j') - rhs) / scale


class CycleTables:
    """Per (bore, cycle) precomputation shared by all designs."""

    def __init__(self, params, amplitude_m, frequency_hz, bores_m, n_steps=None):
        self.amplitude_m = float(amplitude_m)
        self.frequency_hz = float(frequency_hz)
        n = steps_per_period(params, frequency_hz) if n_steps is None else int(n_steps)
        if n % 4:
            raise ValueError('n_steps must be a multiple of 4')
        self.n_steps = n
        self.t, self.z, self.v, self.h = sine_stage_points(amplitude_m, frequency_hz, n)
        w = simpson_weights(n, self.h)
        bores = np.asarray(bores_m, dtype=float)
        nb = len(bores)
        npts = 2 * n + 1
        self.rods_m = np.empty(nb)
        self.rod_areas = np.empty(nb)
        self.qp = np.zeros((nb, npts))
        self.dpf = np.zeros((nb, npts))
        self.area_step = np.zeros((nb, n))
        self.q_mean = np.zeros(nb)
        self.q_scale = np.zeros(nb)
        self.e_friction = np.zeros(nb)
        self.e_local = np.zeros(nb)
        self.e_valves = np.zeros(nb)
        self.e_cracking = np.zeros(nb)
        self.qp_fourier = np.zeros((nb, N_HARMONICS), dtype=complex)
        vmid = self.v[1::2]
        for k, bore in enumerate(bores):
            ok = math.isfinite(bore) and bore > 0.0
            rod = rod_diameter_m(bore, params) if ok else 0.0
            self.rods_m[k] = rod
            self.rod_areas[k] = piston_area_m2(rod) if ok else 0.0
            if not ok:
                continue
            area = active_area_m2(self.v, bore, rod)
            qp = area * np.abs(self.v)
            fr, lo, cv = pipe_loss_terms(qp, params)
            ck = check_valve_cracking_pa(qp, params)
            self.qp[k] = qp
            self.dpf[k] = fr + lo + cv + ck
            self.area_step[k] = active_area_m2(vmid, bore, rod)
            period = 1.0 / frequency_hz
            self.q_mean[k] = float(w @ qp) / period
            self.q_scale[k] = float(qp.max())
            self.e_friction[k] = float(w @ (fr * qp))
            self.e_local[k] = float(w @ (lo * qp))
            self.e_valves[k] = float(w @ (cv * qp))
            self.e_cracking[k] = float(w @ (ck * qp))
            self.qp_fourier[k] = _fourier(qp[0:-1:2], N_HARMONICS)
        self.z_fourier = _fourier(self.z[0:-1:2], N_HARMONICS)
        self.omega = 2.0 * math.pi * frequency_hz


def _fourier(nodes, n_harmonics):
    """Complex coefficients c_k, k = 1..K, of a periodic signal sampled at N nodes."""
    spec = np.fft.rfft(nodes) / len(nodes)
    out = np.zeros(n_harmonics, dtype=complex)
    m = min(n_harmonics, len(spec) - 1)
    out[:m] = spec[1:m + 1]
    return out


def model_scalars(params, tab):
    """Pack the model's scalars and the cycle grid's step into the kernel's vector (K.S_*)."""
    sv = np.zeros(K.N_SCALARS)
    sv[K.S_PI] = params.initial_pressure_pa
    sv[K.S_R] = params.polytropic_index
    sv[K.S_VL1] = params.lpa_installed_gas_volume_m3
    sv[K.S_ETAM] = params.motor_mechanical_efficiency
    sv[K.S_ETAV] = params.motor_volumetric_efficiency
    sv[K.S_JG] = params.rotor_inertia_kg_m2
    sv[K.S_MU] = params.dynamic_viscosity_pa_s
    sv[K.S_CS] = params.motor_slip_coefficient
    sv[K.S_CV] = params.motor_viscous_drag_coefficient
    sv[K.S_CF] = params.motor_friction_coefficient
    sv[K.S_TC] = params.motor_constant_friction_torque_nm
    sv[K.S_ETAGB] = params.gearbox_efficiency
    sv[K.S_TGD] = params.gearbox_drag_torque_nm
    sv[K.S_TGB] = params.generator_bearing_friction_torque_nm
    sv[K.S_TH] = params.generator_hysteresis_torque_nm
    sv[K.S_BE] = params.generator_eddy_current_coefficient_nm_s_per_rad
    sv[K.S_WEPS] = params.friction_smoothing_speed_rad_per_s
    sv[K.S_FRAC] = params.min_gas_volume_fraction
    sv[K.S_PRATED] = params.rated_pressure_pa
    sv[K.S_TOL] = params.steady_state_tolerance
    sv[K.S_MAXPER] = params.max_steady_state_periods
    sv[K.S_H] = tab.h
    sv[K.S_OMEGA] = tab.omega
    return sv


def _pipe_energies(tab, bidx):
    return np.column_stack([tab.e_friction[bidx], tab.e_local[bidx], tab.e_valves[bidx],
                            tab.e_cracking[bidx]])


def _eta_peak(out, e_pipe):
    """(eta_r, peak force) of raw kernel outputs (for the grid-convergence check)."""
    e_mech = out[:, K.O_E_ACC] + e_pipe.sum(axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        eta = np.where(e_mech > 0.0, out[:, K.O_E_ELE] / np.where(e_mech > 0.0, e_mech, 1.0),
                       0.0)
    return eta, out[:, K.O_PEAK_F]


def _bore_index(designs):
    bores = designs[:, 0]
    good = np.isfinite(bores) & (bores > 0.0)
    uniq = np.unique(bores[good]) if good.any() else np.array([1.0])
    idx = np.zeros(len(bores), dtype=np.int64)
    idx[good] = np.searchsorted(uniq, bores[good])
    return uniq, idx


def _empty(shape, dtype=float):
    return np.zeros(shape, dtype=dtype)


def evaluate(params, designs, cycles, progress=None, chunk=8192, block=1, n_steps=None):
    """
    Evaluate N designs (N, 8) on M duty cycles at periodic steady state.

    ``cycles``: sequence of DutyCycle or an (M, 2) array [amplitude_m, frequency_hz].
    ``progress``: optional callable(done, total) called after each chunk.
    ``n_steps``: RK4 steps per period (multiple of 4); default from params.
    ``chunk``: designs per kernel call (progress granularity); ``block``:
    designs per parallel task.
    Returns a BatchResult of (N, M) arrays; invalid entries have metrics 0.
    """
    designs = np.ascontiguousarray(np.atleast_2d(np.asarray(designs, dtype=float)))
    if designs.ndim != 2 or designs.shape[1] != 8:
        raise ValueError('designs must be an (N, 8) array, got shape %s' % (designs.shape,))
    cyc = cycles_array(cycles)
    n, m = designs.shape[0], cyc.shape[0]
    uniq, bidx = _bore_index(designs)
    raw = np.zeros((n, m, K.N_OUT))
    reason = np.zeros((n, m), dtype=np.int8)
    e_pipe = np.zeros((n, m, 4))
    total = n * m
    done = 0
    for jc in range(m):
        amp, freq = cyc[jc]
        tab = CycleTables(params, amp, freq, uniq, n_steps=n_steps)
        e_pipe[:, jc, :] = _pipe_energies(tab, bidx)
        out = np.zeros((n, K.N_OUT))
        rc = np.zeros(n, dtype=np.int8)
        for s in range(0, n, chunk):
            e = min(n, s + chunk)
            _run(params, designs[s:e], bidx[s:e], tab, out[s:e], rc[s:e], block)
            done += e - s
            if progress is not None:
                progress(done, total)
        # designs whose RK4 step is too coarse for their stiffness: refine the grid
        n_ref = tab.n_steps
        n_used = np.full(n, tab.n_steps)
        for _ in range(params.max_grid_refinements):
            need = np.flatnonzero(out[:, K.O_STIFF] > params.max_step_stiffness)
            if need.size == 0:
                break
            n_ref *= 2
            fine = CycleTables(params, amp, freq, uniq, n_steps=n_ref)
            o2 = np.zeros((need.size, K.N_OUT))
            r2 = np.zeros(need.size, dtype=np.int8)
            _run(params, designs[need], bidx[need], fine, o2, r2, block)
            out[need] = o2
            rc[need] = r2
            e_pipe[need, jc, :] = _pipe_energies(fine, bidx[need])
            n_used[need] = n_ref
        _check_grid_convergence(params, designs, bidx, uniq, amp, freq, out, rc,
                                e_pipe[:, jc, :], n_used, tab.n_steps, block)
        still = (out[:, K.O_STIFF] > params.max_step_stiffness) & (rc == Validity.OK)
        rc[still] = Validity.TOO_STIFF
        raw[:, jc, :] = out
        reason[:, jc] = rc
    return _assemble(params, designs, cyc, raw, reason, e_pipe)


def _check_grid_convergence(params, designs, bidx, uniq, amp, freq, out, rc, e_pipe, n_used,
                            n_base, block):
    """
    Re-solve designs close to the stiffness limit on doubled grids until c_pk and eta_r settle.

    Candidates: valid, step stiffness in (stiffness_check_threshold, max_step_stiffness].  A
    finer solution replaces the current one when c_pk or eta_r moves by more than
    ``grid_convergence_tolerance`` (or the validity changes), and is checked again on the
    next doubling, up to ``max_grid_refinements`` doublings of the base grid.
    """
    tol = params.grid_convergence_tolerance
    stiff = out[:, K.O_STIFF]
    cand = np.flatnonzero((rc == Validity.OK) & (stiff > params.stiffness_check_threshold)
                          & (stiff <= params.max_step_stiffness))
    for n0 in np.unique(n_used[cand]):
        idx = cand[n_used[cand] == n0]
        n_fine = int(n0)
        while idx.size and n_fine < n_base * 2 ** params.max_grid_refinements:
            n_fine *= 2
            fine = CycleTables(params, amp, freq, uniq, n_steps=n_fine)
            o2 = np.zeros((idx.size, K.N_OUT))
            r2 = np.zeros(idx.size, dtype=np.int8)
            _run(params, designs[idx], bidx[idx], fine, o2, r2, block)
            p2 = _pipe_energies(fine, bidx[idx])
            eta1, peak1 = _eta_peak(out[idx], e_pipe[idx])
            eta2, peak2 = _eta_peak(o2, p2)
            with np.errstate(divide='ignore', invalid='ignore'):
                moved = ((r2 != rc[idx]) | (np.abs(eta2 - eta1) > tol * np.abs(eta1))
                         | (np.abs(peak2 - peak1) > tol * np.abs(peak1)))
            take = idx[moved]
            out[take] = o2[moved]
            rc[take] = r2[moved]
            e_pipe[take] = p2[moved]
            n_used[take] = n_fine
            idx = take


#: numba's default (workqueue) threading layer must not run two parallel kernels at
#: once; callers on several threads (a ROS executor) are serialized here.
_KERNEL_LOCK = threading.Lock()


def _run(params, designs, bidx, tab, out, rc, block):
    with _KERNEL_LOCK:
        _run_locked(params, designs, bidx, tab, out, rc, block)


def _run_locked(params, designs, bidx, tab, out, rc, block):
    K.batch_kernel(np.ascontiguousarray(designs), np.ascontiguousarray(bidx), tab.rod_areas,
                   model_scalars(params, tab), tab.z, tab.v, tab.qp, tab.dpf, tab.area_step,
                   tab.n_steps, tab.q_mean, tab.q_scale, out, rc, tab.qp_fourier,
                   tab.z_fourier, block)


def _assemble(params, designs, cyc, raw, reason, e_pipe):
    n, m = reason.shape
    valid = reason == Validity.OK
    eta_v = params.motor_volumetric_efficiency
    eta_m = params.motor_mechanical_efficiency
    e_fr, e_lo, e_cv, e_ck = e_pipe[..., 0], e_pipe[..., 1], e_pipe[..., 2], e_pipe[..., 3]
    e_mech = raw[..., K.O_E_ACC] + e_fr + e_lo + e_cv + e_ck
    e_ele = raw[..., K.O_E_ELE]
    e_load = raw[..., K.O_E_LOAD]
    e_hyd = raw[..., K.O_E_HYD]
    losses, kappa, e_dp2, eta_eff = _component_losses(params, designs, raw)
    freq = cyc[:, 1][None, :]
    amp = cyc[:, 0][None, :]
    omega = 2.0 * np.pi * freq
    vmax = omega * amp
    pos = e_mech > 0.0
    with np.errstate(divide='ignore', invalid='ignore'):
        eta_r = np.where(pos, e_ele / np.where(pos, e_mech, 1.0), 0.0)
        eta_load = np.where(pos, e_load / np.where(pos, e_mech, 1.0), 0.0)
        c_pk = np.where(vmax > 0.0, raw[..., K.O_PEAK_F] / np.where(vmax > 0, vmax, 1.0), 0.0)
        c_eq = np.where(vmax > 0.0, e_mech / np.where(vmax > 0, np.pi * omega * amp * amp,
                                                      1.0), 0.0)
    c_pk = np.broadcast_to(c_pk, (n, m))
    c_eq = np.broadcast_to(c_eq, (n, m))
    fields_ = {
        'eta_r': eta_r, 'eta_load': eta_load, 'e_mech_j': e_mech, 'e_ele_j': e_ele,
        'e_load_j': e_load, 'p_mech_mean_w': e_mech * freq, 'p_ele_mean_w': e_ele * freq,
        'p_load_mean_w': e_load * freq, 'c_pk_ns_per_m': c_pk, 'c_eq_ns_per_m': c_eq,
        'peak_force_n': raw[..., K.O_PEAK_F],
        'e_motor_volumetric_loss_j': (1.0 - eta_v) * (e_hyd + kappa * e_dp2),
        'e_motor_mechanical_loss_j': eta_v * (1.0 - eta_m) * e_hyd,
        'e_pipe_friction_j': e_fr, 'e_local_loss_j': e_lo, 'e_check_valve_loss_j': e_cv,
        'e_rotor_kinetic_change_j': eta_eff * eta_v * raw[..., K.O_DEKIN],
        'e_gas_energy_change_j': raw[..., K.O_DEGAS],
        'e_lpa_rod_work_j': raw[..., K.O_E_ROD],
        'step_stiffness': raw[..., K.O_STIFF],
        'max_pressure_pa': raw[..., K.O_MAX_P],
        'min_hpa_gas_fraction': raw[..., K.O_MIN_GH],
        'min_lpa_gas_fraction': raw[..., K.O_MIN_GL],
        'periods': raw[..., K.O_PERIODS].astype(int),
        'steady_residual': raw[..., K.O_RES], 'v_h_start_m3': raw[..., K.O_V0],
        'q_m_start_m3_per_s': raw[..., K.O_Q0], 'v_h_end_m3': raw[..., K.O_V1],
        'q_m_end_m3_per_s': raw[..., K.O_Q1],
        'e_check_valve_cracking_loss_j': e_ck,
    }
    fields_.update(losses)
    res = {}
    for name, arr in fields_.items():
        arr = np.array(arr, dtype=float)
        if name == 'periods':
            res[name] = arr.astype(np.int32)
            continue
        bad = ~np.isfinite(arr)
        reason[bad & valid] = Validity.NON_FINITE  # never expected; the "no NaN" promise
        arr[bad] = 0.0
        res[name] = arr
    valid = reason == Validity.OK
    # a result that does not conserve energy is an orbit the integration made up, not a
    # solution (a grid too coarse for the design): flag it rather than report it
    imbalance = np.abs(balance_residual(res.__getitem__))
    reason[valid & (imbalance > params.energy_balance_tolerance)] = Validity.ENERGY_IMBALANCE
    valid = reason == Validity.OK
    for name, arr in res.items():
        if name != 'periods':
            arr[~valid] = 0.0
    feasible = valid & (res['c_pk_ns_per_m'] <= params.damping_bound_ns_per_m)
    return BatchResult(feasible=feasible, valid=valid, reason=reason, cycles=cyc, **res)


def _component_losses(params, designs, raw):
    """
    Named energies (J per period) of the issue-10 loss terms, from the kernel's integrals.

    With q the displacement flow, omega_m = 2 pi eta_v q / D_m and omega_g = n_g omega_m:
    slip eta_v kappa int dP^2; Wilson friction eta_v eta_m C_f int dP q; viscous
    C_v mu D_m / (2 pi) int omega_m^2; Coulomb T_c int s omega_m; gearbox (1 - eta_gb) times
    the motor's shaft work, drag T_gd int s omega_g; generator bearing and hysteresis
    T int s omega_g, eddy B_e int omega_g^2.  Returns (terms, kappa, int dP^2, eta_eff).
    """
    p = params
    d_m = designs[:, 1][:, None]
    n_g = designs[:, 2][:, None]
    eta_v = p.motor_volumetric_efficiency
    eta_m = p.motor_mechanical_efficiency
    eta_gb = p.gearbox_efficiency
    c_f = p.motor_friction_coefficient
    mu = p.dynamic_viscosity_pa_s
    eta_eff = eta_m * eta_gb * (1.0 - c_f)
    with np.errstate(divide='ignore', invalid='ignore'):
        kappa = np.where(d_m > 0.0, p.motor_slip_coefficient * d_m / (2.0 * np.pi * mu * eta_v),
                         0.0)
        w_m = np.where(d_m > 0.0, 2.0 * np.pi * eta_v / d_m, 0.0)
    w_g = w_m * n_g
    e_hyd = raw[..., K.O_E_HYD]
    e_dp2 = raw[..., K.O_E_DP2]
    e_q2 = raw[..., K.O_E_Q2]
    e_qs = raw[..., K.O_E_QS]
    viscous = p.motor_viscous_drag_coefficient * mu * d_m / (2.0 * np.pi) * w_m * w_m * e_q2
    coulomb = p.motor_constant_friction_torque_nm * w_m * e_qs
    shaft = eta_v * eta_m * (1.0 - c_f) * e_hyd - viscous - coulomb
    terms = {
        'e_motor_slip_loss_j': eta_v * kappa * e_dp2,
        'e_motor_friction_loss_j': eta_v * eta_m * c_f * e_hyd,
        'e_motor_viscous_loss_j': viscous,
        'e_motor_coulomb_loss_j': coulomb,
        'e_gearbox_loss_j': (1.0 - eta_gb) * shaft,
        'e_gearbox_drag_loss_j': p.gearbox_drag_torque_nm * w_g * e_qs,
        'e_generator_bearing_loss_j': p.generator_bearing_friction_torque_nm * w_g * e_qs,
        'e_generator_hysteresis_loss_j': p.generator_hysteresis_torque_nm * w_g * e_qs,
        'e_generator_eddy_loss_j': (p.generator_eddy_current_coefficient_nm_s_per_rad
                                    * w_g * w_g * e_q2),
    }
    return terms, kappa, e_dp2, eta_eff


def result_field_names():
    return [f.name for f in fields(BatchResult)]
