"""
Numba kernels of the HESA twin.

Fixed-step RK4 on the (V_h, q) state and Newton shooting on the period map;
see docs/twin-model.md and ``batch.py`` for why.

State: V_h, the fluid volume in the HPA, and q = D_m omega_m / (2 pi eta_v), the motor's
displacement flow (in the study's model q is the motor flow Q_m itself; with the Wilson slip
Q_m = q + Q_leak / eta_v).  Equations (docs/twin-model.md, "Model"):

    dV_h/dt = |Q_p| - q - kappa dP_m                     kappa = C_s D_m / (2 pi mu eta_v)
    dq/dt   = a dP_m - b q - c_C s(q)                    s(q) = q / sqrt(q^2 + q_eps^2)

Conventions: a period of N steps (N a multiple of 4) has 2N+1 stage points
j = 0..2N at t_j = j h / 2; the step n uses the points 2n, 2n+1, 2n+2.  The
excitation enters only through per-point arrays (z, v, |Q_p|, dP_f), so any
z_p(t) is handled the same way; for a sine the stroke reversals fall on nodes.
Model scalars reach the kernels packed in one vector (indices ``S_*``, built by
``batch.model_scalars``); validity codes are those of :class:`~.validity.Validity`.
"""

import math

from numba import njit, prange
import numpy as np

from .validity import Validity

# indices of the model-scalar vector (one per parameter set and cycle) ----
S_PI = 0        # initial (installed) pressure P_i
S_R = 1         # polytropic index r
S_VL1 = 2       # installed LPA gas volume
S_ETAM = 3      # motor mechanical efficiency (constant part)
S_ETAV = 4      # motor volumetric efficiency (constant part)
S_JG = 5        # rotor inertia at the generator shaft
S_MU = 6        # dynamic viscosity mu = rho nu
S_CS = 7        # Wilson slip coefficient C_s
S_CV = 8        # Wilson viscous drag coefficient C_v
S_CF = 9        # Wilson friction coefficient C_f
S_TC = 10       # motor constant friction torque T_c (motor shaft)
S_ETAGB = 11    # gearbox efficiency
S_TGD = 12      # gearbox drag torque (generator shaft)
S_TGB = 13      # generator bearing friction torque
S_TH = 14       # generator hysteresis torque
S_BE = 15       # generator eddy-current coefficient
S_WEPS = 16     # smoothing speed of sign() at the generator shaft
S_FRAC = 17     # min gas volume fraction
S_PRATED = 18   # rated pressure
S_TOL = 19      # steady-state tolerance
S_MAXPER = 20   # max periods
S_H = 21        # RK4 step of the cycle's grid
S_OMEGA = 22    # excitation angular frequency
N_SCALARS = 23

# indices of the design-constant vector -----------------------------------
C_PI = 0      # initial (installed) pressure P_i
C_R = 1       # polytropic index r
C_VH1 = 2     # installed HPA gas volume
C_VL1 = 3     # installed LPA gas volume
C_AR = 4      # rod area
C_A = 5       # a = D_m^2 eta_m eta_gb (1 - C_f) / (4 pi^2 n_g^2 eta_v J_g)
C_B = 6       # b = (k_t k_e / (R_i + R_ex) + B_e + eta_gb C_v mu D_m / (2 pi n_g^2)) / J_g
C_PELE = 7    # P_ele = C_PELE * q^2
C_LOADF = 8   # R_ex / (R_i + R_ex)
C_ETAV = 9    # motor volumetric efficiency
C_ETAM = 10   # motor mechanical efficiency
C_OMEGA = 11  # omega_g = C_OMEGA * q
C_KE = 12     # k_e
C_RTOT = 13   # R_i + R_ex
C_KAPPA = 14  # Wilson slip: Q_leak / eta_v = kappa dP_m
C_COUL = 15   # Coulomb terms (motor T_c, gearbox drag, bearing, hysteresis) / (J_g C_OMEGA)
C_QEPS = 16   # smoothing of sign(q): omega_eps / C_OMEGA
C_EXTRA = 17  # 1 when slip or Coulomb terms are active (else the study's equations)
N_CONST = 18

# indices of the per design-cycle output vector ----------------------------
O_E_MECH = 0        # integral F_d v_p dt
O_E_ELE = 1         # integral U_emf^2 / (R_i + R_ex) dt
O_E_LOAD = 2        # integral U_emf^2 R_ex / (R_i + R_ex)^2 dt
O_E_HYD = 3         # integral dP_m q dt (hydraulic energy into the motor's displacement)
O_E_ROD = 4         # integral P_L A_r v_p dt (work of the rod on the LPA gas)
O_E_ACC = 5         # integral dP_m |Q_p| dt (accumulator part of E_mech)
O_PEAK_F = 6        # max |F_d| over the period (refined)
O_MAX_P = 7         # max HPA gas pressure + dP_f (refined between nodes at the maximum)
O_MIN_GH = 8        # min HPA gas volume / installed
O_MIN_GL = 9        # min LPA gas volume / installed
O_V0 = 10           # steady state at the period start
O_Q0 = 11
O_V1 = 12           # state at the end of the measured period
O_Q1 = 13
O_PERIODS = 14      # periods integrated (Newton iterations + measured period)
O_RES = 15          # final scaled periodicity residual
O_DEKIN = 16        # change of 0.5 q^2 / a over the period (rotor kinetic term)
O_DEGAS = 17        # change of the gas energies W_H + W_L over the period
O_STIFF = 18        # max of h * spectral radius of the Jacobian over nodes and Coulomb spans
O_E_Q2 = 19         # integral q^2 dt (viscous, eddy and electrical terms)
O_E_DP2 = 20        # integral dP_m^2 dt (slip term)
O_E_QS = 21         # integral q s(q) dt (Coulomb terms)
N_OUT = 22

R_OK = int(Validity.OK)
R_INVALID_DESIGN = int(Validity.INVALID_DESIGN)
R_HPA = int(Validity.HPA_GAS_EXHAUSTED)
R_LPA = int(Validity.LPA_GAS_EXHAUSTED)
R_OVERPRESSURE = int(Validity.OVERPRESSURE)
R_NOT_CONVERGED = int(Validity.NOT_CONVERGED)
R_NON_FINITE = int(Validity.NON_FINITE)

#: sub-samples per step when the peak pressure is refined between nodes
PEAK_SUBSAMPLES = 16


@njit(cache=True, error_model='numpy')
def design_constants(row, sv, rod_area, out):
    """Fill ``out`` (N_CONST,) from a design row and the model scalars; return a reason."""
    for k in range(8):
        if not (math.isfinite(row[k]) and row[k] > 0.0):
            return R_INVALID_DESIGN
    p_i = sv[S_PI]
    r = sv[S_R]
    eta_m = sv[S_ETAM]
    eta_v = sv[S_ETAV]
    j_g = sv[S_JG]
    d_m = row[1]
    n_g = row[2]
    k_t = row[3]
    r_tot = row[4] + row[5]
    p_h0 = row[6]
    v_h0 = row[7]
    if p_h0 > p_i:
        return R_INVALID_DESIGN
    area = math.pi * row[0] * row[0] / 4.0
    if not (rod_area > 0.0 and rod_area < area):
        return R_INVALID_DESIGN
    eta_gb = sv[S_ETAGB]
    eta_eff = eta_m * eta_gb * (1.0 - sv[S_CF])
    out[C_PI] = p_i
    out[C_R] = r
    out[C_VH1] = v_h0 * (p_h0 / p_i) ** (1.0 / r)
    out[C_VL1] = sv[S_VL1]
    out[C_AR] = rod_area
    out[C_A] = d_m * d_m * eta_eff / (4.0 * math.pi * math.pi * n_g * n_g * eta_v * j_g)
    out[C_B] = (k_t * k_t / (r_tot * j_g) + sv[S_BE] / j_g
                + eta_gb * sv[S_CV] * sv[S_MU] * d_m / (2.0 * math.pi * n_g * n_g * j_g))
    omega = 2.0 * math.pi * eta_v * n_g / d_m
    out[C_OMEGA] = omega
    out[C_KE] = k_t
    out[C_PELE] = (k_t * omega) ** 2 / r_tot
    out[C_LOADF] = row[5] / r_tot
    out[C_ETAV] = eta_v
    out[C_ETAM] = eta_m
    out[C_RTOT] = r_tot
    out[C_KAPPA] = sv[S_CS] * d_m / (2.0 * math.pi * sv[S_MU] * eta_v)
    out[C_COUL] = (eta_gb * sv[S_TC] / n_g + sv[S_TGD] + sv[S_TGB] + sv[S_TH]) / (j_g * omega)
    out[C_QEPS] = sv[S_WEPS] / omega
    out[C_EXTRA] = 1.0 if (out[C_KAPPA] > 0.0 or out[C_COUL] > 0.0) else 0.0
    return R_OK


@njit(cache=True, inline='always', error_model='numpy')
def _gas(v_h, z, c):
    """Return (P_H, P_L, g_H, g_L); g <= 0 means an accumulator is empty."""
    g_h = c[C_VH1] - v_h
    g_l = c[C_VL1] + v_h - c[C_AR] * z
    if g_h <= 0.0 or g_l <= 0.0:
        return 0.0, 0.0, g_h, g_l
    p_h = c[C_PI] * (c[C_VH1] / g_h) ** c[C_R]
    p_l = c[C_PI] * (c[C_VL1] / g_l) ** c[C_R]
    return p_h, p_l, g_h, g_l


@njit(cache=True, inline='always', error_model='numpy')
def _rates(v, q, zj, qpj, c, jac):
    """
    Right-hand side and Jacobian at one stage point.

    Returns (code, k_v, k_q, dP_m, P_H, P_L, g_H, g_L, j10, j00, j11, s): the Jacobian of
    (V_h, q) is [[j00, -1], [j10, j11]]; ``s`` is the smooth sign of q (0 without Coulomb
    terms); ``code`` is R_OK or R_HPA / R_LPA when an accumulator is empty.  The Jacobian is
    only computed when ``jac`` (it costs two divisions; else j10 = 0 and j00, j11 unused).
    """
    p_h, p_l, g_h, g_l = _gas(v, zj, c)
    if g_h <= 0.0 or g_l <= 0.0:
        return ((R_HPA if g_h <= 0.0 else R_LPA), 0.0, 0.0, 0.0, 0.0, 0.0, g_h, g_l, 0.0, 0.0,
                0.0, 0.0)
    dp = p_h - p_l
    a = c[C_A]
    b = c[C_B]
    x = 0.0
    kk = 0.0
    if jac:
        x = p_h / g_h + p_l / g_l
        kk = a * c[C_R] * x
    if c[C_EXTRA] > 0.0:
        kap = c[C_KAPPA]
        coul = c[C_COUL]
        qe = c[C_QEPS]
        den = math.sqrt(q * q + qe * qe)
        s = q / den
        kv = qpj - q - kap * dp
        kq = a * dp - b * q - coul * s
        j00 = -(kap * c[C_R]) * x
        j11 = -b - coul * qe * qe / (den * den * den)
    else:
        s = 0.0
        kv = qpj - q
        kq = a * dp - b * q
        j00 = 0.0
        j11 = -b
    return R_OK, kv, kq, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s


@njit(cache=True, inline='always', error_model='numpy')
def _spectral_radius(j00, j10, j11):
    """Largest |lambda| of the Jacobian [[j00, -1], [j10, j11]] of (V_h, q)."""
    tr = j00 + j11
    det = j00 * j11 + j10
    disc = tr * tr - 4.0 * det
    if disc >= 0.0:
        return 0.5 * (abs(tr) + math.sqrt(disc))
    return math.sqrt(det)


@njit(cache=True, inline='always', error_model='numpy')
def _coulomb_step_radius(q0, q2, q3, q4, q1, j00, j10, c):
    """
    Spectral radius of one RK4 step with the Coulomb terms at their steepest in the step.

    The smooth sign s(q) has its slope c_C / q_eps at q = 0, sharp where q_eps is small, so
    the Jacobian at the nodes misses a step whose stages jump across q = 0 (a shaft that a
    large drag torque stalls): RK4 then settles on a spurious periodic orbit whose energy
    does not balance.  This takes d/dq of -c_C s(q) at the |q| nearest 0 among the step's
    stage values (0 if they change sign), with the node's other Jacobian entries.
    """
    lo = min(q0, q2, q3, q4, q1)
    hi = max(q0, q2, q3, q4, q1)
    q_near = 0.0
    if lo > 0.0:
        q_near = lo
    elif hi < 0.0:
        q_near = -hi
    qe = c[C_QEPS]
    den = math.sqrt(q_near * q_near + qe * qe)
    j11 = -c[C_B] - c[C_COUL] * qe * qe / (den * den * den)
    return _spectral_radius(j00, j10, j11)


#: Below this |r - 1| the gas work takes its series about the isothermal limit (r = 1).
ISOTHERMAL_SERIES_BELOW = 1e-8


@njit(cache=True, error_model='numpy')
def compression_work(p0v0, ratio, r):
    """
    Return the work p0 V0 (ratio^(r-1) - 1) / (r - 1) stored by compressing a gas by ``ratio``.

    Written as p0 V0 expm1((r - 1) ln ratio) / (r - 1), which keeps full precision near
    r = 1 (the closed form loses 1e-16 / |r - 1| to cancellation); at r = 1 (an isothermal
    gas) the closed form is 0 / 0, and the series p0 V0 ln(ratio) (1 + (r - 1) ln(ratio) / 2)
    takes over, so that every index in the calibration's range [1, 1.67] gives a finite energy.
    """
    k = r - 1.0
    log_ratio = math.log(ratio)
    if abs(k) < ISOTHERMAL_SERIES_BELOW:
        return p0v0 * log_ratio * (1.0 + 0.5 * k * log_ratio)
    return p0v0 * math.expm1(k * log_ratio) / k


@njit(cache=True, error_model='numpy')
def gas_energy(v_h, z, c):
    """Return the stored gas energies W_H + W_L (zero at installation, V_h = z = 0)."""
    r = c[C_R]
    g_h = c[C_VH1] - v_h
    g_l = c[C_VL1] + v_h - c[C_AR] * z
    w_h = compression_work(c[C_PI] * c[C_VH1], c[C_VH1] / g_h, r)
    w_l = compression_work(c[C_PI] * c[C_VL1], c[C_VL1] / g_l, r)
    return w_h + w_l


@njit(cache=True, error_model='numpy')
def integrate_period(v0, q0, c, z, vel, qp, dpf, h, n_steps, want_jac, mon, out, g_nodes,
                     p_nodes, rec_v, rec_q, rec_dv):
    """
    Integrate one period from (v0, q0) with RK4 (and its exact variational map).

    Writes Phi(x) to out[O_V1], out[O_Q1], the monodromy to ``mon`` (2x2) when
    ``want_jac``, energies and extrema to ``out``, |dP_m + dP_f| and P_H + dP_f at the nodes
    to ``g_nodes`` and ``p_nodes``, node states and dV_h/dt to ``rec_v``, ``rec_q``,
    ``rec_dv`` (N + 1 each).  Returns R_OK, or R_HPA / R_LPA if an accumulator emptied, or
    R_NON_FINITE (the state then left the model's domain).
    """
    v = v0
    q = q0
    m00 = 1.0
    m01 = 0.0
    m10 = 0.0
    m11 = 1.0
    ar = c[C_AR]
    e_acc = 0.0
    e_hyd = 0.0
    e_q2 = 0.0
    e_rod = 0.0
    e_dp2 = 0.0
    e_qs = 0.0
    max_p = 0.0
    max_rho = 0.0
    min_gh = 1e300
    min_gl = 1e300
    w1 = h / 6.0
    w2 = h / 3.0
    hh = 0.5 * h
    coul = c[C_COUL] if c[C_EXTRA] > 0.0 else 0.0
    for n in range(n_steps):
        j0 = 2 * n
        jm = j0 + 1
        j1 = j0 + 2
        # stage 1
        st = _rates(v, q, z[j0], qp[j0], c, True)
        code, k1v, k1q, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s = st
        if code != R_OK:
            return code
        rec_v[n] = v
        rec_q[n] = q
        g_nodes[n] = abs(dp + dpf[j0])
        pt = p_h + dpf[j0]
        p_nodes[n] = pt
        if pt > max_p:
            max_p = pt
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        rec_dv[n] = k1v
        rho = _spectral_radius(j00, kk, j11)
        if rho > max_rho:
            max_rho = rho
        q_n = q
        j00_n = j00
        kk_n = kk
        e_acc += w1 * dp * qp[j0]
        e_hyd += w1 * dp * q
        e_q2 += w1 * q * q
        e_rod += w1 * p_l * ar * vel[j0]
        e_dp2 += w1 * dp * dp
        e_qs += w1 * q * s
        if want_jac:
            j1_00 = j00 * m00 - m10
            j1_01 = j00 * m01 - m11
            j1_10 = kk * m00 + j11 * m10
            j1_11 = kk * m01 + j11 * m11
        # stage 2
        v2 = v + hh * k1v
        q2 = q + hh * k1q
        st = _rates(v2, q2, z[jm], qp[jm], c, want_jac)
        code, k2v, k2q, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s = st
        if code != R_OK:
            return code
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        e_acc += w2 * dp * qp[jm]
        e_hyd += w2 * dp * q2
        e_q2 += w2 * q2 * q2
        e_rod += w2 * p_l * ar * vel[jm]
        e_dp2 += w2 * dp * dp
        e_qs += w2 * q2 * s
        if want_jac:
            s00 = m00 + hh * j1_00
            s01 = m01 + hh * j1_01
            s10 = m10 + hh * j1_10
            s11 = m11 + hh * j1_11
            j2_00 = j00 * s00 - s10
            j2_01 = j00 * s01 - s11
            j2_10 = kk * s00 + j11 * s10
            j2_11 = kk * s01 + j11 * s11
        # stage 3
        v3 = v + hh * k2v
        q3 = q + hh * k2q
        st = _rates(v3, q3, z[jm], qp[jm], c, want_jac)
        code, k3v, k3q, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s = st
        if code != R_OK:
            return code
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        e_acc += w2 * dp * qp[jm]
        e_hyd += w2 * dp * q3
        e_q2 += w2 * q3 * q3
        e_rod += w2 * p_l * ar * vel[jm]
        e_dp2 += w2 * dp * dp
        e_qs += w2 * q3 * s
        if want_jac:
            s00 = m00 + hh * j2_00
            s01 = m01 + hh * j2_01
            s10 = m10 + hh * j2_10
            s11 = m11 + hh * j2_11
            j3_00 = j00 * s00 - s10
            j3_01 = j00 * s01 - s11
            j3_10 = kk * s00 + j11 * s10
            j3_11 = kk * s01 + j11 * s11
        # stage 4
        v4 = v + h * k3v
        q4 = q + h * k3q
        st = _rates(v4, q4, z[j1], qp[j1], c, want_jac)
        code, k4v, k4q, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s = st
        if code != R_OK:
            return code
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        e_acc += w1 * dp * qp[j1]
        e_hyd += w1 * dp * q4
        e_q2 += w1 * q4 * q4
        e_rod += w1 * p_l * ar * vel[j1]
        e_dp2 += w1 * dp * dp
        e_qs += w1 * q4 * s
        if want_jac:
            s00 = m00 + h * j3_00
            s01 = m01 + h * j3_01
            s10 = m10 + h * j3_10
            s11 = m11 + h * j3_11
            j4_00 = j00 * s00 - s10
            j4_01 = j00 * s01 - s11
            j4_10 = kk * s00 + j11 * s10
            j4_11 = kk * s01 + j11 * s11
            m00 += w1 * (j1_00 + 2.0 * (j2_00 + j3_00) + j4_00)
            m01 += w1 * (j1_01 + 2.0 * (j2_01 + j3_01) + j4_01)
            m10 += w1 * (j1_10 + 2.0 * (j2_10 + j3_10) + j4_10)
            m11 += w1 * (j1_11 + 2.0 * (j2_11 + j3_11) + j4_11)
        v += w1 * (k1v + 2.0 * (k2v + k3v) + k4v)
        q += w1 * (k1q + 2.0 * (k2q + k3q) + k4q)
        if not (math.isfinite(v) and math.isfinite(q)):
            return R_NON_FINITE
        if coul > 0.0:
            rho = _coulomb_step_radius(q_n, q2, q3, q4, q, j00_n, kk_n, c)
            if rho > max_rho:
                max_rho = rho
    # end node (= start node of the next period)
    jn = 2 * n_steps
    code, kv, kq, dp, p_h, p_l, g_h, g_l, kk, j00, j11, s = _rates(v, q, z[jn], qp[jn], c, False)
    if code != R_OK:
        return code
    g_nodes[n_steps] = abs(p_h - p_l + dpf[jn])
    pt = p_h + dpf[jn]
    p_nodes[n_steps] = pt
    if pt > max_p:
        max_p = pt
    if g_h < min_gh:
        min_gh = g_h
    if g_l < min_gl:
        min_gl = g_l
    rec_v[n_steps] = v
    rec_q[n_steps] = q
    rec_dv[n_steps] = kv
    out[O_V1] = v
    out[O_Q1] = q
    out[O_E_ACC] = e_acc
    out[O_E_HYD] = e_hyd
    out[O_E_Q2] = e_q2
    out[O_E_DP2] = e_dp2
    out[O_E_QS] = e_qs
    out[O_E_ELE] = c[C_PELE] * e_q2
    out[O_E_LOAD] = c[C_PELE] * e_q2 * c[C_LOADF]
    out[O_E_ROD] = e_rod
    out[O_MAX_P] = max_p
    out[O_MIN_GH] = min_gh / c[C_VH1]
    out[O_MIN_GL] = min_gl / c[C_VL1]
    out[O_STIFF] = h * max_rho
    if want_jac:
        mon[0, 0] = m00
        mon[0, 1] = m01
        mon[1, 0] = m10
        mon[1, 1] = m11
    if not math.isfinite(e_acc + e_hyd + e_q2 + e_rod):
        return R_NON_FINITE
    return R_OK


@njit(cache=True, error_model='numpy')
def _force_mid(c, z, dpf, j, v_a, v_b, dv_a, dv_b, h, area):
    """|F_d| at the stage point j between two nodes, V_h by cubic Hermite (RK4 dense output)."""
    v_mid = 0.5 * (v_a + v_b) + 0.125 * h * (dv_a - dv_b)
    p_h, p_l, g_h, g_l = _gas(v_mid, z[j], c)
    if g_h <= 0.0 or g_l <= 0.0:
        return 0.0
    return abs(p_h - p_l + dpf[j]) * area


@njit(cache=True, error_model='numpy')
def _parabola_max(fm, f0, fp):
    """Return the max of a parabola through (-1, fm), (0, f0), (1, fp) on [-1, 1]."""
    top = max(fm, f0, fp)
    den = fm - 2.0 * f0 + fp
    if den < 0.0:
        s = 0.5 * (fm - fp) / den
        if -1.0 <= s <= 1.0:
            val = f0 - 0.25 * (fm - fp) * s
            if val > top:
                top = val
    return top


@njit(cache=True, error_model='numpy')
def peak_force(g_nodes, area_step, n_steps, c, z, dpf, rec_v, rec_dv, h):
    """
    Return max |F_d| over the period from node values g = |dP_m + dP_f|.

    ``area_step[n]`` is A_out on step n (nodes n, n+1).  Each node is taken with
    the areas of both adjacent steps (one-sided limits at stroke reversals).  At
    the maximum the force is also evaluated at the neighbouring step midpoints
    (cubic Hermite dense output of V_h) and refined by a parabola at spacing
    h / 2, on the smooth side(s) of the node.  The period is closed (node
    n_steps = node 0).
    """
    best = -1.0
    best_n = 0
    for n in range(n_steps):
        a_right = area_step[n]
        a_left = area_step[n - 1] if n > 0 else area_step[n_steps - 1]
        f = g_nodes[n] * max(a_right, a_left)
        if f > best:
            best = f
            best_n = n
    n = best_n
    n_prev = n - 1 if n > 0 else n_steps - 1
    a_right = area_step[n]
    a_left = area_step[n_prev]
    # one-sided values at the node, and the force at the two adjacent midpoints
    f_left = g_nodes[n] * a_left
    f_right = g_nodes[n] * a_right
    m_left = _force_mid(c, z, dpf, 2 * n_prev + 1, rec_v[n_prev], rec_v[n], rec_dv[n_prev],
                        rec_dv[n], h, a_left)
    m_right = _force_mid(c, z, dpf, 2 * n + 1, rec_v[n], rec_v[n + 1], rec_dv[n],
                         rec_dv[n + 1], h, a_right)
    e_left = g_nodes[n_prev] * a_left
    e_right = g_nodes[n + 1] * a_right
    top = best
    if a_right == a_left:
        # smooth through the node: best three of five points at spacing h / 2
        vals = np.empty(5)
        vals[0] = e_left
        vals[1] = m_left
        vals[2] = f_left
        vals[3] = m_right
        vals[4] = e_right
        k = 2
        for i in range(5):
            if vals[i] > vals[k]:
                k = i
        if 0 < k < 4:
            top = max(top, _parabola_max(vals[k - 1], vals[k], vals[k + 1]))
        else:
            top = max(top, vals[k])
    else:
        # stroke reversal: refine inside each adjacent smooth piece
        top = max(top, _parabola_max(e_left, m_left, f_left))
        top = max(top, _parabola_max(f_right, m_right, e_right))
    return top


@njit(cache=True, error_model='numpy')
def peak_pressure(p_nodes, n_steps, c, dpf, rec_v, rec_dv, h):
    """
    Return max(P_H + dP_f) over the period, refined between the nodes around the maximum.

    The node maximum is refined on the two steps next to it: V_h from the cubic Hermite
    dense output of RK4 (node values and dV_h/dt), dP_f quadratic through the step's three
    stage points (exact there, smooth inside a step), PEAK_SUBSAMPLES points per step.
    """
    best = -1e300
    best_n = 0
    for n in range(n_steps):
        if p_nodes[n] > best:
            best = p_nodes[n]
            best_n = n
    top = best
    for side in range(2):
        m = best_n - 1 + side
        if m < 0:
            m = n_steps - 1
        v_a = rec_v[m]
        v_b = rec_v[m + 1]
        d_a = h * rec_dv[m]
        d_b = h * rec_dv[m + 1]
        f0 = dpf[2 * m]
        fm = dpf[2 * m + 1]
        f1 = dpf[2 * m + 2]
        for k in range(1, PEAK_SUBSAMPLES):
            th = k / PEAK_SUBSAMPLES
            t2 = th * th
            t3 = t2 * th
            vh = ((2.0 * t3 - 3.0 * t2 + 1.0) * v_a + (t3 - 2.0 * t2 + th) * d_a
                  + (-2.0 * t3 + 3.0 * t2) * v_b + (t3 - t2) * d_b)
            g_h = c[C_VH1] - vh
            if g_h <= 0.0:
                return 1e300
            df = (2.0 * (th - 0.5) * (th - 1.0) * f0 - 4.0 * th * (th - 1.0) * fm
                  + 2.0 * th * (th - 0.5) * f1)
            pt = c[C_PI] * (c[C_VH1] / g_h) ** c[C_R] + df
            if pt > top:
                top = pt
    return top


@njit(cache=True, error_model='numpy')
def mean_pressure_bounds(c, q_mean):
    """
    Exact bounds of the steady-state mean dP_m from the period averages of both equations.

    mean dV_h/dt = 0 and mean dq/dt = 0 give mean(dP_m) (a + b kappa) = b mean|Q_p| +
    c_C mean(s(q)), with |s| <= 1.  Returns (estimate with s = 1, lower bound); without slip
    and Coulomb terms both are (b / a) mean|Q_p| exactly.
    """
    if c[C_EXTRA] > 0.0:
        den = c[C_A] + c[C_B] * c[C_KAPPA]
        return ((c[C_B] * q_mean + c[C_COUL]) / den,
                (c[C_B] * q_mean - c[C_COUL]) / den)
    target = c[C_B] / c[C_A] * q_mean
    return target, target


@njit(cache=True, error_model='numpy')
def initial_guess(c, target, frac_min):
    """Quasi-static guess: the V_h with dP_m(V_h, z = 0) = target (the mean pressure)."""
    lo = 0.0
    hi = c[C_VH1] * (1.0 - frac_min)
    if target <= 0.0:
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p_h, p_l, g_h, g_l = _gas(mid, 0.0, c)
        if g_h <= 0.0 or g_l <= 0.0 or p_h - p_l > target:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-12 * c[C_VH1]:
            break
    return 0.5 * (lo + hi)


@njit(cache=True, error_model='numpy')
def linear_guess(c, v_bar, q_bar, qf, zf, omega):
    """
    State at t = 0 of the periodic solution linearized about (v_bar, q_bar).

    dx/dt = J x + [|Q_p| - mean - kappa kz z, a kz z], J = [[-kappa kv, -1], [a kv, -b']]
    (b' = b + c_C s'(q_bar)); the forcings are given by their complex Fourier coefficients
    qf[k - 1], zf[k - 1] (harmonic k, k = 1..K; signal = sum 2 Re(c_k exp(i k omega t))).
    """
    p_h, p_l, g_h, g_l = _gas(v_bar, 0.0, c)
    if g_h <= 0.0 or g_l <= 0.0:
        return v_bar, q_bar
    a = c[C_A]
    b = c[C_B]
    kv = c[C_R] * (p_h / g_h + p_l / g_l)
    kz = -c[C_R] * p_l * c[C_AR] / g_l
    kap = 0.0
    if c[C_EXTRA] > 0.0:
        kap = c[C_KAPPA]
        qe = c[C_QEPS]
        den = math.sqrt(q_bar * q_bar + qe * qe)
        b = b + c[C_COUL] * qe * qe / (den * den * den)
    dv = 0.0
    dq = 0.0
    for k in range(qf.shape[0]):
        s = 1j * omega * (k + 1)
        f1 = qf[k]
        f2 = a * kz * zf[k]
        # (s I - J) X = F with s I - J = [[s + kappa kv, 1], [-a kv, s + b']]
        m00 = s
        if kap > 0.0:
            f1 = f1 - kap * kz * zf[k]
            m00 = s + kap * kv
        m01 = 1.0 + 0j
        m10 = -a * kv + 0j
        m11 = s + b
        det = m00 * m11 - m01 * m10
        x0 = (m11 * f1 - m01 * f2) / det
        x1 = (-m10 * f1 + m00 * f2) / det
        dv += 2.0 * x0.real
        dq += 2.0 * x1.real
    return v_bar + dv, q_bar + dq


@njit(cache=True, error_model='numpy')
def _domain_reason(out, frac_min, p_rated, fallback):
    """Reason of a failed search: the last integrated period's domain violation, if any."""
    if out[O_MIN_GH] < frac_min:
        return R_HPA
    if out[O_MIN_GL] < frac_min:
        return R_LPA
    if out[O_MAX_P] > p_rated:
        return R_OVERPRESSURE
    return fallback


@njit(cache=True, error_model='numpy')
def solve_design(c, z, vel, qp, dpf, area_step, n_steps, q_mean, q_scale, sv, out, rec_v,
                 rec_q, rec_dv, qf, zf):
    """Periodic steady state of one design on one cycle; fills ``out``; returns a reason."""
    for k in range(N_OUT):
        out[k] = 0.0
    h = sv[S_H]
    omega = sv[S_OMEGA]
    frac_min = sv[S_FRAC]
    p_rated = sv[S_PRATED]
    tol = sv[S_TOL]
    max_periods = int(sv[S_MAXPER])
    g_nodes = np.empty(n_steps + 1)
    p_nodes = np.empty(n_steps + 1)
    mon = np.empty((2, 2))
    # exact necessary conditions of a steady state: mean dP_m from both period averages
    target, target_lo = mean_pressure_bounds(c, q_mean)
    if target_lo >= p_rated:
        return R_OVERPRESSURE
    # mean P_H > mean dP_m: even a gas volume at the allowed fraction cannot hold it
    if c[C_PI] * (1.0 / frac_min) ** c[C_R] <= target_lo:
        return R_HPA
    v_g = initial_guess(c, target, frac_min)
    q_bar = q_mean
    if c[C_EXTRA] > 0.0:
        q_bar = q_mean - c[C_KAPPA] * target
    p_h, p_l, g_h, g_l = _gas(v_g, 0.0, c)
    x0 = p_h / g_h + p_l / (c[C_VL1] + v_g)
    kk0 = c[C_A] * c[C_R] * x0
    j00 = 0.0
    j11 = -c[C_B]
    if c[C_EXTRA] > 0.0:
        qe = c[C_QEPS]
        den = math.sqrt(q_bar * q_bar + qe * qe)
        j00 = -(c[C_KAPPA] * c[C_R]) * x0
        j11 = -c[C_B] - c[C_COUL] * qe * qe / (den * den * den)
    out[O_STIFF] = h * _spectral_radius(j00, kk0, j11)
    # first guesses, in turn, until one period stays inside the model's domain:
    # the periodic solution of the model linearized about the quasi-static state,
    # the quasi-static state itself, then q = |Q_p(0)| (a stiff accumulator
    # makes q follow |Q_p|), then their mean
    v_scale = c[C_VH1]
    qs = q_scale if q_scale > 0.0 else 1.0
    periods = 0
    res = 1e300
    st = R_NOT_CONVERGED
    v = v_g
    q = q_bar
    for attempt in range(4):
        if attempt == 0:
            v, q = linear_guess(c, v_g, q_bar, qf, zf, omega)
            if not (c[C_VH1] - v > frac_min * c[C_VH1] and math.isfinite(q)):
                continue
        elif attempt == 1:
            v = v_g
            q = q_bar
        elif attempt == 2:
            v = v_g
            q = qp[0]
        else:
            v = v_g
            q = 0.5 * (q_bar + qp[0])
        st = integrate_period(v, q, c, z, vel, qp, dpf, h, n_steps, True, mon, out, g_nodes,
                              p_nodes, rec_v, rec_q, rec_dv)
        periods += 1
        if st == R_OK:
            break
    if st != R_OK:
        out[O_PERIODS] = periods
        return st
    converged = False
    jac_skip_residual = 1e-4
    while True:
        fv = out[O_V1] - v
        fq = out[O_Q1] - q
        res = max(abs(fv) / v_scale, abs(fq) / qs)
        if res <= tol:
            converged = True
            break
        if periods >= max_periods:
            break
        # Newton step on Phi(x) - x = 0 with the monodromy matrix
        a00 = mon[0, 0] - 1.0
        a01 = mon[0, 1]
        a10 = mon[1, 0]
        a11 = mon[1, 1] - 1.0
        det = a00 * a11 - a01 * a10
        if det == 0.0 or not math.isfinite(det):
            dv = fv
            dq = fq
        else:
            dv = -(a11 * fv - a01 * fq) / det
            dq = -(-a10 * fv + a00 * fq) / det
        # close to the fixed point (quadratic convergence) the next period is most
        # likely the measured one: skip its variational equations (if it is not,
        # the current monodromy serves the next step, a chord step)
        jac = res > jac_skip_residual
        lam = 1.0
        st = R_NOT_CONVERGED
        vn = v
        qn = q
        while lam > 1e-3 and periods < max_periods:
            vn = v + lam * dv
            qn = q + lam * dq
            st = integrate_period(vn, qn, c, z, vel, qp, dpf, h, n_steps, jac, mon, out,
                                  g_nodes, p_nodes, rec_v, rec_q, rec_dv)
            periods += 1
            if st == R_OK:
                break
            lam *= 0.25
        if st != R_OK:
            out[O_PERIODS] = periods
            return _domain_reason(out, frac_min, p_rated, st)
        v = vn
        q = qn
    out[O_PERIODS] = periods
    out[O_RES] = res
    out[O_V0] = v
    out[O_Q0] = q
    if not converged:
        return _domain_reason(out, frac_min, p_rated, R_NOT_CONVERGED)
    out[O_PEAK_F] = peak_force(g_nodes, area_step, n_steps, c, z, dpf, rec_v, rec_dv, h)
    out[O_MAX_P] = peak_pressure(p_nodes, n_steps, c, dpf, rec_v, rec_dv, h)
    out[O_E_MECH] = out[O_E_ACC]  # pipe part added by the caller (design independent)
    out[O_DEKIN] = 0.5 * (out[O_Q1] ** 2 - q * q) / c[C_A]
    out[O_DEGAS] = gas_energy(out[O_V1], z[2 * n_steps], c) - gas_energy(v, z[0], c)
    if out[O_MIN_GH] < frac_min:
        return R_HPA
    if out[O_MIN_GL] < frac_min:
        return R_LPA
    if out[O_MAX_P] > p_rated:
        return R_OVERPRESSURE
    for k in range(N_OUT):
        if not math.isfinite(out[k]):
            return R_NON_FINITE
    return R_OK


@njit(cache=True, parallel=True, error_model='numpy')
def batch_kernel(designs, bore_idx, rod_areas, sv, z, vel, qp_tab, dpf_tab, area_tab, n_steps,
                 q_mean_tab, q_scale_tab, out, reason, qf_tab, zf, block):
    """Evaluate designs (N, 8) on one cycle, in parallel over blocks of ``block`` designs."""
    n = designs.shape[0]
    n_blocks = (n + block - 1) // block
    for ib in prange(n_blocks):
        c = np.empty(N_CONST)
        rec_v = np.empty(n_steps + 1)
        rec_q = np.empty(n_steps + 1)
        rec_dv = np.empty(n_steps + 1)
        start = ib * block
        stop = min(n, start + block)
        for i in range(start, stop):
            k = bore_idx[i]
            code = design_constants(designs[i], sv, rod_areas[k], c)
            if code != R_OK:
                for m in range(N_OUT):
                    out[i, m] = 0.0
                reason[i] = code
                continue
            reason[i] = solve_design(c, z, vel, qp_tab[k], dpf_tab[k], area_tab[k], n_steps,
                                     q_mean_tab[k], q_scale_tab[k], sv, out[i], rec_v, rec_q,
                                     rec_dv, qf_tab[k], zf)


@njit(cache=True, error_model='numpy')
def integrate_series(v0, q0, c, z, qp, hs, rec_v, rec_q):
    """
    RK4 over an arbitrary grid (step n of length hs[n], stage points 2n, 2n+1, 2n+2).

    Records node states; returns (reason, last valid node index).
    """
    v = v0
    q = q0
    n_steps = hs.shape[0]
    rec_v[0] = v
    rec_q[0] = q
    for n in range(n_steps):
        h = hs[n]
        j0 = 2 * n
        jm = j0 + 1
        j1 = j0 + 2
        code, k1v, k1q, _, _, _, _, _, _, _, _, _ = _rates(v, q, z[j0], qp[j0], c, False)
        if code != R_OK:
            return code, n
        code, k2v, k2q, _, _, _, _, _, _, _, _, _ = _rates(v + 0.5 * h * k1v, q + 0.5 * h * k1q,
                                                           z[jm], qp[jm], c, False)
        if code != R_OK:
            return code, n
        code, k3v, k3q, _, _, _, _, _, _, _, _, _ = _rates(v + 0.5 * h * k2v, q + 0.5 * h * k2q,
                                                           z[jm], qp[jm], c, False)
        if code != R_OK:
            return code, n
        code, k4v, k4q, _, _, _, _, _, _, _, _, _ = _rates(v + h * k3v, q + h * k3q, z[j1],
                                                           qp[j1], c, False)
        if code != R_OK:
            return code, n
        v += h / 6.0 * (k1v + 2.0 * (k2v + k3v) + k4v)
        q += h / 6.0 * (k1q + 2.0 * (k2q + k3q) + k4q)
        if not (math.isfinite(v) and math.isfinite(q)):
            return R_NON_FINITE, n
        rec_v[n + 1] = v
        rec_q[n + 1] = q
    return R_OK, n_steps
