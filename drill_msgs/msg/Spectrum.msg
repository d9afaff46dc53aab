# Single-sided amplitude spectrum of one signal over a sliding window.

uint8 SIGNAL_BIT_SPEED=0
uint8 SIGNAL_STRING_TORSION=1
uint8 SIGNAL_TOP_DRIVE_SPEED=2

std_msgs/Header header

# Which signal was analysed: one of the SIGNAL_* constants.
uint8 signal
# Human-readable name of the signal, e.g. "bit_speed".
string signal_name
# [Hz] sample rate of the analysed samples.
float64 sample_rate
# Window function applied before the FFT, e.g. "hann" or "rectangular".
string window
# Number of samples in the window.
uint32 window_length

# [Hz] frequency of each bin.
float64[] frequencies
# Single-sided amplitude of each bin, in the unit of the signal (mean removed).
float64[] magnitudes

# [Hz] frequency of the largest bin above DC.
float64 peak_frequency
# Amplitude of that bin.
float64 peak_magnitude
# [-] stick-slip severity (omega_max - omega_min) / (2 * omega_mean) over the window.
float64 stick_slip_severity
