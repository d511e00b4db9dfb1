"""
Numba kernels of the HESA twin.

Fixed-step RK4 on the (V_h, Q_m) state and Newton shooting on the period map;
see docs/twin-model.md and ``batch.py`` for why.

Conventions: a period of N steps (N a multiple of 4) has 2N+1 stage points
j = 0..2N at t_j = j h / 2; the step n uses the points 2n, 2n+1, 2n+2.  The
excitation enters only through per-point arrays (z, v, |Q_p|, dP_f), so any
z_p(t) is handled the same way; for a sine the stroke reversals fall on nodes.
"""

import math

from numba import njit, prange
import numpy as np

# indices of the design-constant vector -----------------------------------
C_PI = 0      # initial (installed) pressure P_i
C_R = 1       # polytropic index r
C_VH1 = 2     # installed HPA gas volume
C_VL1 = 3     # installed LPA gas volume
C_AR = 4      # rod area
C_A = 5       # a = D_m^2 eta_m / (4 pi^2 n_g^2 eta_v J_g)
C_B = 6       # b = k_t k_e / ((R_i + R_ex) J_g)
C_PELE = 7    # P_ele = C_PELE * Q_m^2
C_LOADF = 8   # R_ex / (R_i + R_ex)
C_ETAV = 9    # motor volumetric efficiency
C_ETAM = 10   # motor mechanical efficiency
C_OMEGA = 11  # omega_g = C_OMEGA * Q_m
C_KE = 12     # k_e
C_RTOT = 13   # R_i + R_ex
N_CONST = 14

# indices of the per design-cycle output vector ----------------------------
O_E_MECH = 0        # integral F_d v_p dt
O_E_ELE = 1         # integral U_emf^2 / (R_i + R_ex) dt
O_E_LOAD = 2        # integral U_emf^2 R_ex / (R_i + R_ex)^2 dt
O_E_HYD = 3         # integral dP_m Q_m dt (hydraulic energy into the motor)
O_E_ROD = 4         # integral P_L A_r v_p dt (work of the rod on the LPA gas)
O_E_ACC = 5         # integral dP_m |Q_p| dt (accumulator part of E_mech)
O_PEAK_F = 6        # max |F_d| over the period (refined)
O_MAX_P = 7         # max HPA gas pressure + dP_f over nodes
O_MIN_GH = 8        # min HPA gas volume / installed
O_MIN_GL = 9        # min LPA gas volume / installed
O_V0 = 10           # steady state at the period start
O_Q0 = 11
O_V1 = 12           # state at the end of the measured period
O_Q1 = 13
O_PERIODS = 14      # periods integrated (Newton iterations + measured period)
O_RES = 15          # final scaled periodicity residual
O_DEKIN = 16        # change of 0.5 Q_m^2 / a over the period (rotor kinetic term)
O_DEGAS = 17        # change of the gas energies W_H + W_L over the period
O_STIFF = 18        # max over nodes of h * spectral radius of the Jacobian (RK4 step quality)
N_OUT = 19

R_OK = 0
R_INVALID_DESIGN = 1
R_HPA = 2
R_LPA = 3
R_OVERPRESSURE = 4
R_NOT_CONVERGED = 5
R_NON_FINITE = 6


@njit(cache=True, error_model='numpy')
def design_constants(row, p_i, r, v_l1, eta_m, eta_v, j_g, rod_area, out):
    """Fill ``out`` (N_CONST,) from a design row; return a reason code (0 if fine)."""
    for k in range(8):
        if not (math.isfinite(row[k]) and row[k] > 0.0):
            return R_INVALID_DESIGN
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
    out[C_PI] = p_i
    out[C_R] = r
    out[C_VH1] = v_h0 * (p_h0 / p_i) ** (1.0 / r)
    out[C_VL1] = v_l1
    out[C_AR] = rod_area
    out[C_A] = d_m * d_m * eta_m / (4.0 * math.pi * math.pi * n_g * n_g * eta_v * j_g)
    out[C_B] = k_t * k_t / (r_tot * j_g)
    omega = 2.0 * math.pi * eta_v * n_g / d_m
    out[C_OMEGA] = omega
    out[C_KE] = k_t
    out[C_PELE] = (k_t * omega) ** 2 / r_tot
    out[C_LOADF] = row[5] / r_tot
    out[C_ETAV] = eta_v
    out[C_ETAM] = eta_m
    out[C_RTOT] = r_tot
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
def _spectral_radius(kk, b):
    """Largest |lambda| of the Jacobian [[0, -1], [kk, -b]] of (V_h, Q_m)."""
    disc = b * b - 4.0 * kk
    if disc >= 0.0:
        return 0.5 * (b + math.sqrt(disc))
    return math.sqrt(kk)


@njit(cache=True, error_model='numpy')
def gas_energy(v_h, z, c):
    """Return the stored gas energies W_H + W_L (zero at installation, V_h = z = 0)."""
    r = c[C_R]
    g_h = c[C_VH1] - v_h
    g_l = c[C_VL1] + v_h - c[C_AR] * z
    w_h = c[C_PI] * c[C_VH1] / (r - 1.0) * ((c[C_VH1] / g_h) ** (r - 1.0) - 1.0)
    w_l = c[C_PI] * c[C_VL1] / (r - 1.0) * ((c[C_VL1] / g_l) ** (r - 1.0) - 1.0)
    return w_h + w_l


@njit(cache=True, error_model='numpy')
def integrate_period(v0, q0, c, z, vel, qp, dpf, h, n_steps, want_jac, mon, out, g_nodes,
                     rec_v, rec_q, rec_dv):
    """
    Integrate one period from (v0, q0) with RK4 (and its exact variational map).

    Writes Phi(x) to out[O_V1], out[O_Q1], the monodromy to ``mon`` (2x2) when
    ``want_jac``, energies and extrema to ``out``, |dP_m + dP_f| at the nodes to
    ``g_nodes``, node states and dV_h/dt to ``rec_v``, ``rec_q``, ``rec_dv``
    (N + 1 each).  Returns R_OK, or R_HPA / R_LPA if an accumulator emptied, or
    R_NON_FINITE (the state then left the model's domain).
    """
    v = v0
    q = q0
    m00 = 1.0
    m01 = 0.0
    m10 = 0.0
    m11 = 1.0
    a = c[C_A]
    b = c[C_B]
    r = c[C_R]
    ar = c[C_AR]
    e_acc = 0.0
    e_hyd = 0.0
    e_q2 = 0.0
    e_rod = 0.0
    max_p = 0.0
    max_rho = 0.0
    min_gh = 1e300
    min_gl = 1e300
    w1 = h / 6.0
    w2 = h / 3.0
    hh = 0.5 * h
    for n in range(n_steps):
        j0 = 2 * n
        jm = j0 + 1
        j1 = j0 + 2
        # stage 1
        p_h, p_l, g_h, g_l = _gas(v, z[j0], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return R_HPA if g_h <= 0.0 else R_LPA
        dp = p_h - p_l
        rec_v[n] = v
        rec_q[n] = q
        g_nodes[n] = abs(dp + dpf[j0])
        pt = p_h + dpf[j0]
        if pt > max_p:
            max_p = pt
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        k1v = qp[j0] - q
        k1q = a * dp - b * q
        rec_dv[n] = k1v
        kk = a * r * (p_h / g_h + p_l / g_l)
        rho = _spectral_radius(kk, b)
        if rho > max_rho:
            max_rho = rho
        e_acc += w1 * dp * qp[j0]
        e_hyd += w1 * dp * q
        e_q2 += w1 * q * q
        e_rod += w1 * p_l * ar * vel[j0]
        if want_jac:
            j1_00 = -m10
            j1_01 = -m11
            j1_10 = kk * m00 - b * m10
            j1_11 = kk * m01 - b * m11
        # stage 2
        v2 = v + hh * k1v
        q2 = q + hh * k1q
        p_h, p_l, g_h, g_l = _gas(v2, z[jm], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return R_HPA if g_h <= 0.0 else R_LPA
        dp = p_h - p_l
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        k2v = qp[jm] - q2
        k2q = a * dp - b * q2
        e_acc += w2 * dp * qp[jm]
        e_hyd += w2 * dp * q2
        e_q2 += w2 * q2 * q2
        e_rod += w2 * p_l * ar * vel[jm]
        if want_jac:
            kk = a * r * (p_h / g_h + p_l / g_l)
            s00 = m00 + hh * j1_00
            s01 = m01 + hh * j1_01
            s10 = m10 + hh * j1_10
            s11 = m11 + hh * j1_11
            j2_00 = -s10
            j2_01 = -s11
            j2_10 = kk * s00 - b * s10
            j2_11 = kk * s01 - b * s11
        # stage 3
        v3 = v + hh * k2v
        q3 = q + hh * k2q
        p_h, p_l, g_h, g_l = _gas(v3, z[jm], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return R_HPA if g_h <= 0.0 else R_LPA
        dp = p_h - p_l
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        k3v = qp[jm] - q3
        k3q = a * dp - b * q3
        e_acc += w2 * dp * qp[jm]
        e_hyd += w2 * dp * q3
        e_q2 += w2 * q3 * q3
        e_rod += w2 * p_l * ar * vel[jm]
        if want_jac:
            kk = a * r * (p_h / g_h + p_l / g_l)
            s00 = m00 + hh * j2_00
            s01 = m01 + hh * j2_01
            s10 = m10 + hh * j2_10
            s11 = m11 + hh * j2_11
            j3_00 = -s10
            j3_01 = -s11
            j3_10 = kk * s00 - b * s10
            j3_11 = kk * s01 - b * s11
        # stage 4
        v4 = v + h * k3v
        q4 = q + h * k3q
        p_h, p_l, g_h, g_l = _gas(v4, z[j1], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return R_HPA if g_h <= 0.0 else R_LPA
        dp = p_h - p_l
        if g_h < min_gh:
            min_gh = g_h
        if g_l < min_gl:
            min_gl = g_l
        k4v = qp[j1] - q4
        k4q = a * dp - b * q4
        e_acc += w1 * dp * qp[j1]
        e_hyd += w1 * dp * q4
        e_q2 += w1 * q4 * q4
        e_rod += w1 * p_l * ar * vel[j1]
        if want_jac:
            kk = a * r * (p_h / g_h + p_l / g_l)
            s00 = m00 + h * j3_00
            s01 = m01 + h * j3_01
            s10 = m10 + h * j3_10
            s11 = m11 + h * j3_11
            j4_00 = -s10
            j4_01 = -s11
            j4_10 = kk * s00 - b * s10
            j4_11 = kk * s01 - b * s11
            m00 += w1 * (j1_00 + 2.0 * (j2_00 + j3_00) + j4_00)
            m01 += w1 * (j1_01 + 2.0 * (j2_01 + j3_01) + j4_01)
            m10 += w1 * (j1_10 + 2.0 * (j2_10 + j3_10) + j4_10)
            m11 += w1 * (j1_11 + 2.0 * (j2_11 + j3_11) + j4_11)
        v += w1 * (k1v + 2.0 * (k2v + k3v) + k4v)
        q += w1 * (k1q + 2.0 * (k2q + k3q) + k4q)
        if not (math.isfinite(v) and math.isfinite(q)):
            return R_NON_FINITE
    # end node (= start node of the next period)
    jn = 2 * n_steps
    p_h, p_l, g_h, g_l = _gas(v, z[jn], c)
    if g_h <= 0.0 or g_l <= 0.0:
        return R_HPA if g_h <= 0.0 else R_LPA
    g_nodes[n_steps] = abs(p_h - p_l + dpf[jn])
    pt = p_h + dpf[jn]
    if pt > max_p:
        max_p = pt
    if g_h < min_gh:
        min_gh = g_h
    if g_l < min_gl:
        min_gl = g_l
    rec_v[n_steps] = v
    rec_q[n_steps] = q
    rec_dv[n_steps] = qp[jn] - q
    out[O_V1] = v
    out[O_Q1] = q
    out[O_E_ACC] = e_acc
    out[O_E_HYD] = e_hyd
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
def initial_guess(c, q_mean, frac_min):
    """Quasi-static guess: mean dP_m = (b / a) mean|Q_p| at z = 0; returns (V_h, dP_target)."""
    target = c[C_B] / c[C_A] * q_mean
    lo = 0.0
    hi = c[C_VH1] * (1.0 - frac_min)
    if target <= 0.0:
        return 0.0, target
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        p_h, p_l, g_h, g_l = _gas(mid, 0.0, c)
        if g_h <= 0.0 or g_l <= 0.0 or p_h - p_l > target:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-12 * c[C_VH1]:
            break
    return 0.5 * (lo + hi), target


@njit(cache=True, error_model='numpy')
def linear_guess(c, v_bar, q_bar, qf, zf, omega):
    """
    State at t = 0 of the periodic solution linearized about (v_bar, q_bar).

    dx/dt = J x + [|Q_p| - mean, a dP_m/dz z], J = [[0, -1], [a k_V, -b]]; the
    forcings are given by their complex Fourier coefficients qf[k - 1], zf[k - 1]
    (harmonic k, k = 1..K; signal = sum 2 Re(c_k exp(i k omega t))).
    """
    p_h, p_l, g_h, g_l = _gas(v_bar, 0.0, c)
    if g_h <= 0.0 or g_l <= 0.0:
        return v_bar, q_bar
    a = c[C_A]
    b = c[C_B]
    kv = c[C_R] * (p_h / g_h + p_l / g_l)
    kz = -c[C_R] * p_l * c[C_AR] / g_l
    dv = 0.0
    dq = 0.0
    for k in range(qf.shape[0]):
        s = 1j * omega * (k + 1)
        f1 = qf[k]
        f2 = a * kz * zf[k]
        # (s I - J) X = F with s I - J = [[s, 1], [-a kv, s + b]]
        m00 = s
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
def solve_design(c, z, vel, qp, dpf, area_step, h, n_steps, q_mean, q_scale, frac_min,
                 p_rated, tol, max_periods, out, rec_v, rec_q, rec_dv, qf, zf, omega):
    """Periodic steady state of one design on one cycle; fills ``out``; returns a reason."""
    for k in range(N_OUT):
        out[k] = 0.0
    g_nodes = np.empty(n_steps + 1)
    mon = np.empty((2, 2))
    # exact necessary conditions of a steady state: mean dP_m = (b / a) mean |Q_p|
    v_g, target = initial_guess(c, q_mean, frac_min)
    if target >= p_rated:
        return R_OVERPRESSURE
    # mean P_H > mean dP_m: even a gas volume at the allowed fraction cannot hold it
    if c[C_PI] * (1.0 / frac_min) ** c[C_R] <= target:
        return R_HPA
    p_h, p_l, g_h, g_l = _gas(v_g, 0.0, c)
    kk0 = c[C_A] * c[C_R] * (p_h / g_h + p_l / (c[C_VL1] + v_g))
    out[O_STIFF] = h * _spectral_radius(kk0, c[C_B])
    # first guesses, in turn, until one period stays inside the model's domain:
    # the periodic solution of the model linearized about the quasi-static state,
    # the quasi-static state itself, then Q_m = |Q_p(0)| (a stiff accumulator
    # makes Q_m follow |Q_p|), then their mean
    v_scale = c[C_VH1]
    qs = q_scale if q_scale > 0.0 else 1.0
    periods = 0
    res = 1e300
    st = R_NOT_CONVERGED
    v = v_g
    q = q_mean
    for attempt in range(4):
        if attempt == 0:
            v, q = linear_guess(c, v_g, q_mean, qf, zf, omega)
            if not (c[C_VH1] - v > frac_min * c[C_VH1] and math.isfinite(q)):
                continue
        elif attempt == 1:
            v = v_g
            q = q_mean
        elif attempt == 2:
            v = v_g
            q = qp[0]
        else:
            v = v_g
            q = 0.5 * (q_mean + qp[0])
        st = integrate_period(v, q, c, z, vel, qp, dpf, h, n_steps, True, mon, out, g_nodes,
                              rec_v, rec_q, rec_dv)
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
                                  g_nodes, rec_v, rec_q, rec_dv)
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
def batch_kernel(designs, bore_idx, rod_areas, p_i, r, v_l1, eta_m, eta_v, j_g, z, vel,
                 qp_tab, dpf_tab, area_tab, h, n_steps, q_mean_tab, q_scale_tab, frac_min,
                 p_rated, tol, max_periods, out, reason, qf_tab, zf, omega, block):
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
            code = design_constants(designs[i], p_i, r, v_l1, eta_m, eta_v, j_g,
                                    rod_areas[k], c)
            if code != R_OK:
                for m in range(N_OUT):
                    out[i, m] = 0.0
                reason[i] = code
                continue
            reason[i] = solve_design(c, z, vel, qp_tab[k], dpf_tab[k], area_tab[k], h,
                                     n_steps, q_mean_tab[k], q_scale_tab[k], frac_min,
                                     p_rated, tol, max_periods, out[i], rec_v, rec_q, rec_dv,
                                     qf_tab[k], zf, omega)


@njit(cache=True, error_model='numpy')
def integrate_series(v0, q0, c, z, qp, hs, rec_v, rec_q):
    """
    RK4 over an arbitrary grid (step n of length hs[n], stage points 2n, 2n+1, 2n+2).

    Records node states; returns (reason, last valid node index).
    """
    v = v0
    q = q0
    a = c[C_A]
    b = c[C_B]
    n_steps = hs.shape[0]
    rec_v[0] = v
    rec_q[0] = q
    for n in range(n_steps):
        h = hs[n]
        j0 = 2 * n
        jm = j0 + 1
        j1 = j0 + 2
        p_h, p_l, g_h, g_l = _gas(v, z[j0], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return (R_HPA if g_h <= 0.0 else R_LPA), n
        k1v = qp[j0] - q
        k1q = a * (p_h - p_l) - b * q
        v2 = v + 0.5 * h * k1v
        q2 = q + 0.5 * h * k1q
        p_h, p_l, g_h, g_l = _gas(v2, z[jm], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return (R_HPA if g_h <= 0.0 else R_LPA), n
        k2v = qp[jm] - q2
        k2q = a * (p_h - p_l) - b * q2
        v3 = v + 0.5 * h * k2v
        q3 = q + 0.5 * h * k2q
        p_h, p_l, g_h, g_l = _gas(v3, z[jm], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return (R_HPA if g_h <= 0.0 else R_LPA), n
        k3v = qp[jm] - q3
        k3q = a * (p_h - p_l) - b * q3
        v4 = v + h * k3v
        q4 = q + h * k3q
        p_h, p_l, g_h, g_l = _gas(v4, z[j1], c)
        if g_h <= 0.0 or g_l <= 0.0:
            return (R_HPA if g_h <= 0.0 else R_LPA), n
        k4v = qp[j1] - q4
        k4q = a * (p_h - p_l) - b * q4
        v += h / 6.0 * (k1v + 2.0 * (k2v + k3v) + k4v)
        q += h / 6.0 * (k1q + 2.0 * (k2q + k3q) + k4q)
        if not (math.isfinite(v) and math.isfinite(q)):
            return R_NON_FINITE, n
        rec_v[n + 1] = v
        rec_q[n + 1] = q
    return R_OK, n_steps
