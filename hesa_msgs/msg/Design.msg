# One HESA design: the eight variables of the design vector chi, in SI units (REP-103).
#
# The study optimizes the first four; the other four default to the twin's parameter file.
# A field left at 0 means "use the default" (for internal_resistance_ohm: derive it from the
# torque constant, R_i = R_i0 (k_t / k_t0)^2, as for a rewound motor of the same frame).

float64 bore_m                      # piston bore D [m]
float64 motor_displacement_m3       # hydraulic motor displacement D_m [m^3 per revolution]
float64 gear_ratio                  # gearbox ratio n_g, generator turns per motor turn [-]
float64 torque_constant_nm_per_a    # generator torque constant k_t = speed constant k_e [N m/A]
float64 internal_resistance_ohm     # generator internal resistance R_i [Ohm]; 0 = from k_t
float64 external_resistance_ohm     # external load R_ex [Ohm]; 0 = default
float64 hpa_precharge_pressure_pa   # high-pressure accumulator pre-charge P_H0 [Pa]; 0 = default
float64 hpa_volume_m3               # high-pressure accumulator volume V_H0 [m^3]; 0 = default
