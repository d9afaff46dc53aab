# One scalar of every primitive type the Rust generator supports
# (wstring is left out: it has no cdr-encoding mapping).

bool flag
byte octet
char letter
float32 single
float64 double
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
string text
