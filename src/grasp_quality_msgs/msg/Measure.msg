# One quality measure of a grasp (README, "Measures"): its registry name, value, unit and a note
# (how it was computed, e.g. "exact Minkowski sum", or why it is 0).

string name                       # e.g. "epsilon_linf", "gravity_resistance"
float64 value
string unit                       # e.g. "N per N of total normal force (torque / r)"
string note
