# HESA digital twin: every constant of the model, SI units (REP-103).
# Spec: shared/spec/hesa-twin-model.md. Each entry: value, unit, source.
# source 'study' = given by Zhou et al. (Table III prototype unless noted);
# source 'decision' = not given by the study, with the reason in 'reason'.
# The loader checks that each unit matches the field's SI unit.

# --- cylinder -------------------------------------------------------------
bore_m:
  value: 0.0635
  unit: m
  source: study
  reason: Table III, D = 63.5 mm (2.5 in)
rod_table_bores_m:
  value: [0.025, 0.032, 0.040, 0.050, 0.0635, 0.063, 0.080]
  unit: m
  source: decision
  reason: ISO 3320 medium rod series (63.5 mm bore of the prototype -> 35 mm rod); sorted by the loader
rod_table_diameters_m:
  value: [0.014, 0.018, 0.022, 0.028, 0.035, 0.036, 0.045]
  unit: m
  source: decision
  reason: ISO 3320 medium rod diameters matching rod_table_bores_m; linear interpolation between bores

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
