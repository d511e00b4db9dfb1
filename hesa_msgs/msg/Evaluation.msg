# What the twin computes for one design under one duty cycle, over whole periods of the
# periodic steady state. Energies are per measured period.

# Validity codes (the model's equations hold only while the components do).
uint8 VALID=0

bool valid                      # false: the design leaves the model's validity, see reason
uint8 validity_code             # 0 = valid; other codes are listed in docs/twin-model.md
string validity_reason          # human-readable reason when not valid
bool feasible                   # valid and c_pk <= damping bound c+

float64 eta_r                   # E_ele / E_mech, the study's objective [-]
float64 eta_load                # E_load / E_mech, energy reaching the load [-]
float64 mechanical_energy_j     # E_mech = integral F_d v_p dt [J]
float64 electrical_energy_j     # E_ele = integral U_emf^2 / (R_i + R_ex) dt [J]
float64 load_energy_j           # E_load = integral U_emf^2 R_ex / (R_i + R_ex)^2 dt [J]
float64 mechanical_power_w      # mean mechanical input power [W]
float64 electrical_power_w      # mean electrical power [W]
float64 load_power_w            # mean power into the load [W]
float64 peak_damping_ns_per_m   # c_pk = max|F_d| / max|v_p| [N s/m]
float64 equivalent_damping_ns_per_m  # c_eq = E_mech / (pi omega Z^2) [N s/m]
float64 peak_force_n            # max |F_d| [N]
