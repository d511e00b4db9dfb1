# A sinusoidal duty cycle: piston displacement z_p(t) = Z sin(2 pi f t), z_p > 0 compresses.
#
# name selects one of the study's cycles ('C1'..'C6', paper Table I); when name is empty the
# amplitude and frequency fields are used.

string name              # 'C1'..'C6', or empty for a custom cycle
float64 amplitude_m      # displacement amplitude Z [m]
float64 frequency_hz     # excitation frequency f [Hz]
