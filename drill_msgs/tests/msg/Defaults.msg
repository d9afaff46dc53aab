# Constants of several types and fields with default values.

int64 MIN_I64=-9223372036854775808
uint64 MAX_U64=18446744073709551615
float64 RATIO=0.25
bool ENABLED=true
string GREETING="hi, there"
string UNQUOTED=plain text
byte TAG=7
char MARK=65

int32 count 42
float64 gain -0.5
float32 small 1e-3
bool enabled true
string name "drill"
string<=5 code 'ab'
float32[3] weights [1.0, 2.5, -3]
string[] tags ['a', "b, c"]
uint8[<=4] few [1, 2]
int8[2] pair [-128, 127]
float64 integer_written 3
# No default: zero.
uint16 plain
