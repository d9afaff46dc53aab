# Fixed arrays, bounded and unbounded sequences of primitives.

float64[3] triple
# Longer than 32 elements, which needs serde_big_array.
int32[40] long_array
bool[2] flags
char[4] chars
string[3] names
uint8[5] raw
int16[<=5] bounded_ints
string<=8[<=3] bounded_names
float32[] floats
string[] texts
byte[] blob
