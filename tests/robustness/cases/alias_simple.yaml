# expect: anchor '&len' | not allowed
l1: &len 0.5
l2: *len
m1: 8.0
m2: 8.0
g: 10.0
