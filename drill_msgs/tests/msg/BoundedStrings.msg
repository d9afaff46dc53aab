string<=10 short_text
string<=3[2] tiny_pair
string unbounded
