# HESA digital twin: every constant of the model, SI units (REP-103).
# Spec: shared/spec/hesa-twin-model.md. Each entry: value, unit, source.
# source 'study' = given by Zhou et al. (Table III prototype unless noted);
# source 'decision' = not given by the study, with the reason in 'reason';
# source 'literature' = taken from the publication named in 'reference'.
# Presets: this file is the 'study' preset; data/preset_gear_motor.yaml overrides it.
# The loader checks that each unit matches the field's SI unit.

# --- cylinder -------------------------------------------------------------
bore_m:
  value: 0.0635
  unit: m
  source: study
  reason: Table III, D = 63.5 mm (2.5 in)
rod_table_bores_m:
  value: [0.025, 0.032, 0.040, 0.050, 0.063, 0.080]
  unit: m
  source: literature
  reference: ISO 3320:2013, Fluid power systems and components - Cylinder bores and piston rod diameters (bores of the learning space, spec section 5)
  reason: ISO 3320 bores with their medium-series rods as listed by the spec; the 63.5 mm (2.5 in) prototype bore is not an ISO bore and is interpolated (36.3 mm rod), so the table stays monotone (issue 11)
rod_table_diameters_m:
  value: [0.014, 0.018, 0.022, 0.028, 0.036, 0.045]
  unit: m
  source: literature
  reference: ISO 3320:2013 medium rod series as listed in the spec (25->14, 32->18, 40->22, 50->28, 63->36, 80->45 mm)
  reason: rod diameters matching rod_table_bores_m; linear interpolation between bores, rod-to-bore ratio kept beyond the ends

# --- fluid and pipeline ---------------------------------------------------
fluid_kinematic_viscosity_m2_per_s:
  value: 2.1e-6
  unit: m^2/s
  source: study
  reason: Table III as printed (2.1e-5 would be a typical VG oil)
fluid_density_kg_per_m3:
  value: 860.0
  unit: kg/m^3
  source: decision
  reason: typical mineral hydraulic oil (literature 850-880)
pipe_length_m:
  value: 2.0
  unit: m
  source: study
  reason: Table III
pipe_inner_diameter_m:
  value: 0.016
  unit: m
  source: study
  reason: Table III, 5/8 in
pipe_roughness_m:
  value: 1.5e-6
  unit: m
  source: decision
  reason: drawn tubing roughness for the Churchill (1977) friction factor
local_loss_coefficient:
  value: 1.0
  unit: '1'
  source: decision
  reason: local resistance coefficient zeta_i (range 0.5-1.8)
local_loss_count:
  value: 6
  unit: '1'
  source: study
  reason: six local resistances (the study's factor 6 in a2)
check_valve_slope_pa_s_per_m3:
  value: 3.0e8
  unit: Pa s/m^3
  source: study
  reason: Table III, brochure slope k_1 of one check valve
check_valves_in_series:
  value: 2
  unit: '1'
  source: study
  reason: two check valves in series per stroke (the a3 term 2 k_1 |Q_p|)

# --- accumulators ---------------------------------------------------------
hpa_precharge_pressure_pa:
  value: 5.0e5
  unit: Pa
  source: study
  reason: Table III, P_H0
hpa_volume_m3:
  value: 0.16e-3
  unit: m^3
  source: study
  reason: Table III, V_H0
lpa_precharge_pressure_pa:
  value: 2.0e5
  unit: Pa
  source: study
  reason: Table III, P_L0
lpa_volume_m3:
  value: 0.32e-3
  unit: m^3
  source: study
  reason: Table III, V_L0
initial_pressure_pa:
  value: 5.0e5
  unit: Pa
  source: study
  reason: Table III, P_i (circuit pressure at installation)
polytropic_index:
  value: 1.4
  unit: '1'
  source: decision
  reason: adiabatic nitrogen as in WEC-Sim's PTO model (range 1.2-1.4)

# --- hydraulic motor, gearbox, generator ----------------------------------
motor_displacement_m3:
  value: 28.0e-6
  unit: m^3
  source: study
  reason: Table III, D_m = 28 cc/rev (per revolution)
motor_mechanical_efficiency:
  value: 0.85
  unit: '1'
  source: decision
  reason: gear motor catalogues (range 0.70-0.92)
motor_volumetric_efficiency:
  value: 0.90
  unit: '1'
  source: decision
  reason: gear motor catalogues (range 0.80-0.95)
rotor_inertia_kg_m2:
  value: 5.6e-5
  unit: kg m^2
  source: study
  reason: Table III, J_g (rotating inertia at the generator)
gear_ratio:
  value: 4.3
  unit: '1'
  source: study
  reason: Table III, n_g
torque_constant_nm_per_a:
  value: 0.242
  unit: N m/A
  source: study
  reason: Table III, k_t = k_e
internal_resistance_ohm:
  value: 3.9
  unit: Ohm
  source: study
  reason: Table III, R_i
reference_torque_constant_nm_per_a:
  value: 0.242
  unit: N m/A
  source: decision
  reason: R_i(k_t) = R_i0 (k_t / k_t0)^2 coupling (same frame rewound), k_t0 of the prototype
reference_internal_resistance_ohm:
  value: 3.9
  unit: Ohm
  source: decision
  reason: R_i(k_t) coupling, R_i0 of the prototype
external_resistance_ohm:
  value: 20.0
  unit: Ohm
  source: decision
  reason: Wang et al., Energies 9(5):386, 2016 used a 20 Ohm load (range 5-50)

# --- constraint and validity ----------------------------------------------
damping_bound_ns_per_m:
  value: 2.4e4
  unit: N s/m
  source: study
  reason: c+ for passenger vehicles, applied to c_pk = max|F_d| / max|v_p|
rated_pressure_pa:
  value: 21.0e6
  unit: Pa
  source: decision
  reason: common gear-motor rating; the highest circuit pressure (HPA gas pressure plus pipeline loss) must stay below it
min_gas_volume_fraction:
  value: 0.05
  unit: '1'
  source: decision
  reason: an accumulator whose gas volume falls below 5 % of its installed volume has bottomed out
steady_state_tolerance:
  value: 1.0e-6
  unit: '1'
  source: decision
  reason: relative periodicity tolerance of (V_h, Q_m), scales V_H1 and max |Q_p|
max_steady_state_periods:
  value: 30
  unit: '1'
  source: decision
  reason: Newton shooting on the period map converges in 2-5 periods; 30 is generous
min_steps_per_period:
  value: 96
  unit: '1'
  source: decision
  reason: fixed-step RK4 grid, multiple of 4 so stroke reversals are grid points; 96 keeps c_pk within 2e-4 of the reference
max_step_s:
  value: 8.0e-3
  unit: s
  source: decision
  reason: RK4 step cap (0.5 Hz -> 252 steps), below the shaft time constant J_g R / k_t^2 (>= 20 ms in the learning space); accuracy checked against solve_ivp in tests/twin
max_step_stiffness:
  value: 0.4
  unit: '1'
  source: decision
  reason: largest h * spectral radius of the (V_h, Q_m) Jacobian accepted on a grid; stiffer designs (1-3 % of the learning space on C2-C4, near-exhausted HPA gas, where c_pk is most sensitive) are re-solved on a refined grid
max_grid_refinements:
  value: 4
  unit: '1'
  source: decision
  reason: grid doublings allowed for stiff designs (up to 16x the default steps)

grid_convergence_tolerance:
  value: 1.0e-4
  unit: '1'
  source: decision
  reason: designs with a step stiffness above stiffness_check_threshold are re-solved on the doubled grid; when c_pk or eta_r moves by more than this (relative) the finer solution is taken and checked again (issue 11 stiffness edge)
stiffness_check_threshold:
  value: 0.3
  unit: '1'
  source: decision
  reason: h * spectral radius above which a design's grid convergence is checked (below it the learning-space c_pk error against an 8x finer grid is at most 7e-5)
energy_balance_tolerance:
  value: 1.0e-4
  unit: '1'
  source: decision
  reason: a valid result's period energy balance (E_mech + LPA rod work against E_ele, the named losses and the storage changes) must close to this fraction of E_mech, else it is flagged ENERGY_IMBALANCE; valid results close to 2.8e-6 or better on the full learning space x six cycles of both presets; a grid loosened below the designs' stiffness made results off by up to 1e4 E_mech (docs/twin-model.md)

# --- preset and component loss terms (issue 10) ---------------------------
# The study's model has none of these losses: the values below switch them off
# exactly (results equal the study model's bit for bit). The gear-motor preset
# (data/preset_gear_motor.yaml) sets published gear-motor/generator values.
preset:
  value: study
  unit: '-'
  source: decision
  reason: the study's model (Zhou et al.), constant motor efficiencies, no further losses
motor_slip_coefficient:
  value: 0.0
  unit: '1'
  source: study
  reason: Wilson slip coefficient C_s, Q_leak = C_s D_m dP_m / (2 pi mu); the study models leakage by eta_v only
motor_viscous_drag_coefficient:
  value: 0.0
  unit: '1'
  source: study
  reason: Wilson viscous drag coefficient C_v, torque loss C_v mu D_m omega_m / (2 pi); none in the study
motor_friction_coefficient:
  value: 0.0
  unit: '1'
  source: study
  reason: Wilson friction coefficient C_f, torque loss C_f D_m dP_m / (2 pi); none in the study (eta_m only)
motor_constant_friction_torque_nm:
  value: 0.0
  unit: N m
  source: study
  reason: McCandlish-Dorey constant torque loss T_c sign(omega_m) at the motor shaft; none in the study
gearbox_efficiency:
  value: 1.0
  unit: '1'
  source: study
  reason: torque efficiency of the gearbox (motor to generator); the study's gearbox is lossless
gearbox_drag_torque_nm:
  value: 0.0
  unit: N m
  source: study
  reason: no-load drag torque of the gearbox referred to the generator shaft; none in the study
generator_bearing_friction_torque_nm:
  value: 0.0
  unit: N m
  source: study
  reason: generator bearing (and brush) friction torque, Coulomb; none in the study
generator_hysteresis_torque_nm:
  value: 0.0
  unit: N m
  source: study
  reason: iron hysteresis loss as a constant drag torque (loss power proportional to speed); none in the study
generator_eddy_current_coefficient_nm_s_per_rad:
  value: 0.0
  unit: N m s/rad
  source: study
  reason: iron eddy-current loss as a viscous torque B_e omega_g (loss power proportional to speed squared); none in the study
check_valve_cracking_pressure_pa:
  value: 0.0
  unit: Pa
  source: study
  reason: cracking pressure of one check valve (drop P_c + k_1 |Q| while open); the study has the slope k_1 only
friction_smoothing_speed_rad_per_s:
  value: 1.0
  unit: rad/s
  source: decision
  reason: the Coulomb terms use sign(omega) ~ omega / sqrt(omega^2 + w^2) at the generator shaft (smooth for Newton shooting); 1 rad/s is far below running speeds (hundreds of rad/s)
