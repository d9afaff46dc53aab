# The plant's (or rig's) protection state: its interlocks (machine limits) and the watchdog on
# the controller's commands. Latched: a late subscriber gets the current state.

uint8 STATE_NORMAL=0
uint8 STATE_WATCHDOG=1
uint8 STATE_TRIPPED=2

std_msgs/Header header

# One of the STATE_* constants.
uint8 state
# The state as a word: "normal", "watchdog" or "tripped".
string state_name
# Why the state was entered; empty when normal.
string reason
# [s] time since the last drive command, in the plant's clock; -1 before the first.
float64 command_age
# [V] drive command applied now (armature voltage on the dc_motor drive, V_in on the rig's
# speed_loop drive), after the watchdog's ramp or a trip.
float64 drive_command
