# What the twin computes for one design under one duty cycle, over whole periods of the
# periodic steady state. Energies are per measured period.

# Validity codes (the model's equations hold only while the components do).
uint8 VALID=0
uint8 INVALID_DESIGN=1          # non-finite or non-positive size, or HPA pre-charge above P_i
uint8 HPA_GAS_EXHAUSTED=2       # high-pressure accumulator bottomed out
uint8 LPA_GAS_EXHAUSTED=3       # low-pressure accumulator bottomed out
uint8 OVERPRESSURE=4            # circuit pressure above the rated pressure
uint8 NOT_CONVERGED=5           # no periodic steady state within the allowed periods
uint8 NON_FINITE=6              # the integration produced a non-finite value
uint8 TOO_STIFF=7               # too stiff for the finest allowed grid
uint8 ENERGY_IMBALANCE=8        # the period's energy balance does not close (not a solution)

bool valid                      # false: the design leaves the model's validity, see reason
uint8 validity_code             # one of the constants above (hesa_twin_pkg.core.validity.Validity)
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
