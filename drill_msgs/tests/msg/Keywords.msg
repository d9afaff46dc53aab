# Field names that are Rust keywords.
int32 type
float64 match
uint8 loop
string ref
bool move
